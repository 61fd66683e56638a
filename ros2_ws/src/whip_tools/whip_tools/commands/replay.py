"""
whip replay: republish a bag's messages with their recorded timing.

Publish the messages of a rosbag2 bag (MCAP) to running nodes or viewers with their
recorded timing; /clock is replayed from the bag.
"""
import sys

from .. import arguments

HELP = 'republish a bag with its recorded timing'


def add_arguments(parser) -> None:
    """Return the options of `whip replay`."""
    parser.add_argument('bag', help='bag directory (metadata.yaml + .mcap)')
    parser.add_argument('--rate', type=arguments.positive_float, default=1.0,
                        help='speed factor')
    parser.add_argument('--topics', nargs='+', help='only these topics (default: all)')
    parser.add_argument('--loop', action='store_true',
                        help='start over at the end, until Ctrl-C')
    parser.add_argument('--wait', type=arguments.positive_float, default=5.0, metavar='SECONDS',
                        help='wait up to this long for a subscriber on every topic before '
                        'starting (default 5; discovery can take a few seconds)')


def main(args) -> int:
    """Replay the bag."""
    from whip_bag.bag import check_bag

    from ..replay import replay
    from ..ros_client import ros_node
    check_bag(args.bag)
    with ros_node('whip_replay') as node:
        count = replay(node, args.bag, rate=args.rate, topics=args.topics, loop=args.loop,
                       wait_for_subscribers_s=args.wait,
                       report=lambda line: print(line, file=sys.stderr))
    print(f'published {count} messages from {args.bag}', file=sys.stderr)
    return 0
