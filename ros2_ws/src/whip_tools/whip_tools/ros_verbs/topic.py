"""
whip ros topic echo|hz TOPIC: a topic's messages, or its rate.

`echo TOPIC` prints each message as YAML, "---" between them (--once: one; --field F: that
field only, e.g. header.stamp); `hz TOPIC` prints the average rate, min, max and std dev
over the last --window messages every second. The type is the graph's (the topic's
publishers).
"""
import statistics
import threading
import time

from ..arguments import UsageError

HELP = "a topic's messages as YAML (echo) or its rate (hz), as ros2 topic does"


def add_arguments(parser) -> None:
    """echo|hz TOPIC and their options."""
    parser.add_argument('action', choices=('echo', 'hz'))
    parser.add_argument('topic')
    parser.add_argument('--once', action='store_true', help='echo: one message, then exit')
    parser.add_argument('--field', help='echo: only this field (dotted, e.g. header.stamp)')
    parser.add_argument('--count', type=int, default=0, help='stop after N messages')
    parser.add_argument('--window', type=int, default=100, help='hz: messages averaged')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='s to wait for the topic to appear (default 10)')


def main(args) -> int:
    """Echo or measure until Ctrl-C (or --once / --count)."""
    from ..ros_client import ros_node
    from ..ros_messages import field, interface, to_yaml
    if args.field and args.action != 'echo':
        raise UsageError('--field is for echo')
    topic = args.topic if args.topic.startswith('/') else '/' + args.topic
    count = 1 if args.once else args.count
    with ros_node('whip_ros_topic') as node:
        deadline = time.monotonic() + args.timeout
        while True:
            types = dict(node.get_topic_names_and_types()).get(topic)
            if types or time.monotonic() > deadline:
                break
            time.sleep(0.1)
        if not types:
            raise RuntimeError(f'no topic {topic} within {args.timeout:g} s (start the system '
                               'with whip up)')
        kind = interface(types[0])
        done, stamps, seen = threading.Event(), [], [0]

        def heard(message):
            seen[0] += 1
            if args.action == 'echo':
                shown = field(message, args.field) if args.field else message
                print(to_yaml(shown) if hasattr(shown, 'get_fields_and_field_types')
                      else shown, flush=True)
                print('---', flush=True)
            else:
                stamps.append(time.monotonic())
                del stamps[:-args.window - 1]
            if count and seen[0] >= count:
                done.set()
        node.create_subscription(kind, topic, heard, _qos_for(node, topic))
        try:
            while not done.wait(1.0):
                if args.action == 'hz' and len(stamps) > 2:
                    gaps = [b - a for a, b in zip(stamps[:-1], stamps[1:])]
                    mean = statistics.mean(gaps)
                    print(f'average rate: {1 / mean:.3f}\n\tmin: {min(gaps):.3f}s max: '
                          f'{max(gaps):.3f}s std dev: {statistics.pstdev(gaps):.5f}s window: '
                          f'{len(gaps) + 1}', flush=True)
        except KeyboardInterrupt:
            pass
    return 0


def _qos_for(node, topic):
    """Return a QoS that hears every publisher of `topic`: latched ones' last message too."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    infos = node.get_publishers_info_by_topic(topic)
    latched = infos and all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                            for i in infos)
    if latched:
        return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
    return QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT)
