"""
whip bag: bag tools (describe a bag, repair a killed recording).

Tools for rosbag2 bags.
"""
import sys

HELP = 'bag tools: describe a bag (as ros2 bag info), repair a killed recording'


def add_arguments(parser) -> None:
    """`whip bag info` and `whip bag repair`."""
    verbs = parser.add_subparsers(dest='verb', required=True)
    info = verbs.add_parser(
        'info', help='what a bag holds: its files, duration, topics, types and counts',
        description='Print what `ros2 bag info` prints of a rosbag2 bag: files, size, '
        'storage, duration, start and end, messages, and each topic with its type, count and '
        'serialization format.')
    info.add_argument('path', help='the bag directory')
    repair = verbs.add_parser(
        'repair', help="rewrite a killed recording's readable messages into a complete bag",
        description='A recorder killed with SIGKILL leaves an .mcap without its summary and '
        'without metadata.yaml. This reads the messages up to where the file is cut off and '
        'writes them, with their topics and log times, into a new complete bag (PATH-repaired '
        'unless --out), leaving PATH as it is.')
    repair.add_argument('path', help='the damaged bag directory')
    repair.add_argument('--out', help='where to write the repaired bag (default PATH-repaired)')


def main(args) -> int:
    """Describe or repair the bag."""
    if args.verb == 'info':
        from whip_bag.bag import bag_info
        print(bag_info(args.path))
        return 0
    from whip_bag.bag import repair_bag
    out, count = repair_bag(args.path, args.out)
    print(f'recovered {count} messages of {args.path} into {out}', file=sys.stderr)
    print(out)
    return 0
