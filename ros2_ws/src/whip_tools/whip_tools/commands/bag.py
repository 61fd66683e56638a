"""whip bag: bag tools (repair a killed recording)."""
import sys

HELP = 'bag tools: repair a killed recording'
DESCRIPTION = 'Tools for rosbag2 bags.'


def add_arguments(parser) -> None:
    """`whip bag repair`."""
    verbs = parser.add_subparsers(dest='verb', required=True)
    repair = verbs.add_parser(
        'repair', help="rewrite a killed recording's readable messages into a complete bag",
        description='A recorder killed with SIGKILL leaves an .mcap without its summary and '
        'without metadata.yaml. This reads the messages up to where the file is cut off and '
        'writes them, with their topics and log times, into a new complete bag (PATH-repaired '
        'unless --out), leaving PATH as it is.')
    repair.add_argument('path', help='the damaged bag directory')
    repair.add_argument('--out', help='where to write the repaired bag (default PATH-repaired)')


def main(args) -> int:
    """Repair the bag."""
    from whip_bag.bag import repair_bag
    out, count = repair_bag(args.path, args.out)
    print(f'recovered {count} messages of {args.path} into {out}', file=sys.stderr)
    print(out)
    return 0
