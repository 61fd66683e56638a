"""`whip`: score a movement, reproduce the study's searches, benchmark.

Run `whip --help` or `whip COMMAND --help` for the options.
"""
import argparse
import json
import sys

from whip_controller.trajectory import Movement

from .episode import EpisodeRunner
from .progress import SearchProgress
from .search import MAX_EVALUATIONS
from .targets import target_position

PARAM_NAMES = 'q0i1 q0i2 q0i3 q0i4 q0f1 q0f2 q0f3 q0f4 D'


def _target(text: str):
    """A study target number (1-6) or 'x,y,z' in metres."""
    try:
        if ',' in text:
            return target_position([float(v) for v in text.split(',')])
        target_position(int(text))
        return int(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _positive_float(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError('must be a positive number')
    return value


def cmd_episode(args) -> int:
    try:
        movement = Movement.from_params(args.params)
    except ValueError as error:
        print(f'whip episode: {error}', file=sys.stderr)
        return 2
    runner = EpisodeRunner(control_period=args.control_period)
    result = runner.run(movement, target_position(args.target))
    if args.json:
        print(json.dumps(result.as_dict()))
    else:
        outcome = 'hit' if result.hit else 'miss'
        print(f'{outcome}: L* = {result.l_star:.6f} m, closest node {result.closest_node} '
              f'at t = {result.closest_time:.4f} s, {result.steps} steps'
              f'{", UNSTABLE" if result.unstable else ""}, {result.wall_s:.2f} s wall')
    return 0


def cmd_reproduce(args) -> int:
    from .reproduce import search_in_process
    progress = SearchProgress(args.max_evaluations)
    try:
        result = search_in_process(args.target, args.max_evaluations, args.log,
                                   on_evaluation=progress)
    finally:
        progress.close()
    summary = {'target': args.target, 'evaluations': result.evaluations,
               'params': result.params, 'l_star': result.l_star, 'hit': result.hit,
               'wall_s': result.wall_s}
    if args.json:
        print(json.dumps(summary))
    else:
        print(f'target {args.target}: {result.evaluations} evaluations, '
              f'L* = {result.l_star:.4f} m ({"hit" if result.hit else "miss"}), '
              f'{result.wall_s:.1f} s')
        print('params (' + PARAM_NAMES + '):')
        print('  ' + ' '.join(f'{v:.3f}' for v in result.params))
    return 0


def cmd_bench(args) -> int:
    from . import bench
    if args.what == 'episode':
        bench.episode_vs_bare(repeats=args.repeats)
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog='whip', description='Whip-targeting with motor primitives (Nah et al. 2023): '
        'score movements, reproduce the DIRECT-L searches of Table 1, benchmark.')
    sub = parser.add_subparsers(dest='command', required=True)

    episode = sub.add_parser(
        'episode', help='score one movement against a target',
        description='Simulate one movement (2.1 s or until a hit) and report L*.')
    episode.add_argument('--target', type=_target, required=True,
                         help='study target 1-6, or x,y,z in metres (shoulder frame)')
    episode.add_argument('--params', type=float, nargs=9, required=True,
                         metavar='P', help=f'the 9 movement parameters: {PARAM_NAMES} '
                         '(rad, rad, s)')
    episode.add_argument('--control-period', type=_positive_float, default=None,
                         metavar='SECONDS', help='controller period, a multiple of the '
                         '0.1 ms physics step (default: every physics step)')
    episode.add_argument('--json', action='store_true',
                         help='print one JSON object (l_star at full precision)')
    episode.set_defaults(func=cmd_episode)

    reproduce = sub.add_parser(
        'reproduce', help='run the DIRECT-L search in-process',
        description='Search the 9 movement parameters with NLopt DIRECT-L and the study\'s '
        'bounds, start point, stopval and budget. Every evaluation is appended to a JSON-lines '
        'log (default runs/). Progress goes to stderr.')
    reproduce.add_argument('--target', type=_target, required=True,
                           help='study target 1-6, or x,y,z in metres')
    reproduce.add_argument('--max-evaluations', type=int, default=MAX_EVALUATIONS,
                           help=f'evaluation budget (default {MAX_EVALUATIONS})')
    reproduce.add_argument('--log', help='evaluation log path (JSON lines, appended)')
    reproduce.add_argument('--json', action='store_true',
                           help='end with one JSON line: target, evaluations, params, '
                           'l_star, hit, wall_s')
    reproduce.set_defaults(func=cmd_reproduce)

    bench = sub.add_parser('bench', help='benchmarks (ratios measured side by side)')
    bench.add_argument('what', choices=['episode'],
                       help='episode: in-process episode vs a bare mj_step loop')
    bench.add_argument('--repeats', type=int, default=7)
    bench.set_defaults(func=cmd_bench)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print('interrupted', file=sys.stderr)
        return 130


if __name__ == '__main__':
    sys.exit(main())
