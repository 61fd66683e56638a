"""
whip report: figures of a search log or a recorded episode.

From an evaluation log (.jsonl): L* against evaluation (Figure 2). From a bag: arm and whip
snapshots (Figure 3), the hand path with its best-fit plane (Figure 5) and an animation of
the throw.
"""
from pathlib import Path

from .. import arguments
from ..arguments import UsageError

HELP = 'PNG figures (and a GIF) of a search log or a recorded episode'


def add_arguments(parser) -> None:
    """Return the options of `whip report`."""
    parser.add_argument('path', help='evaluation log (.jsonl) or bag directory')
    parser.add_argument('--out', help='output directory (default: figures/ beside the input)')
    parser.add_argument('--duration', type=arguments.positive_float,
                        help='movement duration D for the hand path (default: up to the '
                        'closest approach)')
    parser.add_argument('--video', action='store_true',
                        help='a bag only: also render the throw with MuJoCo offscreen (OSMesa) '
                        'to MP4, at real time and 4x slowed down, and a PNG of its last frame')


def main(args) -> int:
    """Write the figures and print their paths."""
    from whip_analysis.report import report
    from whip_bag.bag import check_bag
    path = Path(args.path)
    if not path.exists():
        raise UsageError(f'{path}: no such log or bag')
    if path.suffix != '.jsonl':
        check_bag(path)
    out_dir = args.out or path.resolve().parent / 'figures'
    if args.video and path.suffix == '.jsonl':
        raise UsageError('--video needs a bag (an evaluation log has no episode to render)')
    for figure in report(args.path, out_dir, duration=args.duration, video=args.video):
        print(figure)
    return 0
