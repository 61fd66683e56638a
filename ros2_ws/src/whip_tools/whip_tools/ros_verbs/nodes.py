"""
whip ros nodes: every node of the graph, its state and its endpoints with their types.

Waits for discovery (until the graph has stood still for 3.5 seconds, at most --wait s),
then prints each node as `ros2 node info` does (subscribers, publishers, service servers,
action servers, with their types), with the lifecycle state of a managed node.
"""
import time

HELP = 'every node with its lifecycle state, topics, services and actions (ros2 node info)'
# s: a graph unchanged this long is taken as discovered. Longer than Fast DDS's participant
# announcement period (3 s): a participant that missed this one's first announcements
# (under load) announces itself again only then; with 2 s, a loaded machine listed one of
# the system's three nodes.
SETTLED_S = 3.5
ACTION_SERVICE = '/_action/send_goal'


def add_arguments(parser) -> None:
    """--wait."""
    parser.add_argument('--wait', type=float, default=10.0,
                        help='s of discovery at most (default 10)')


def discovered_graph(node, wait_s: float) -> None:
    """
    Return once the graph has stood still for SETTLED_S, or at wait_s.

    Still: the same nodes, topics and services, another node than this one, and each node
    with its services (a node's name is discovered before its endpoints).
    """
    deadline = time.monotonic() + wait_s
    seen, since = None, time.monotonic()
    while time.monotonic() < deadline:
        names = sorted(node.get_node_names_and_namespaces())
        graph = (names, sorted(node.get_topic_names_and_types()),
                 sorted(node.get_service_names_and_types()))
        if graph != seen:
            seen, since = graph, time.monotonic()
        elif len(names) > 1 and time.monotonic() - since >= SETTLED_S and all(
                node.get_service_names_and_types_by_node(n, ns) for n, ns in names):
            return
        time.sleep(0.05)


def main(args) -> int:
    """Print the graph."""
    from whip_common.services import lifecycle_state, ServiceFailed

    from ..ros_client import ros_node
    with ros_node('whip_ros_nodes') as node:
        discovered_graph(node, args.wait)
        me = node.get_name()
        found = sorted((ns, n) for n, ns in node.get_node_names_and_namespaces() if n != me)
        if not found:
            raise RuntimeError('no nodes on this domain (start the system with whip up; '
                               'ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE must match)')
        for namespace, name in found:
            full = f'{namespace.rstrip("/")}/{name}'
            services = node.get_service_names_and_types_by_node(name, namespace)
            state = ''
            if any(s == f'{full}/get_state' for s, _ in services):
                try:
                    state = f' [{lifecycle_state(node, full, 3.0)}]'
                except ServiceFailed:
                    state = ' [state not answered]'
            print(f'{full}{state}')
            subscribers = node.get_subscriber_names_and_types_by_node(name, namespace)
            publishers = node.get_publisher_names_and_types_by_node(name, namespace)
            sections = (('Subscribers', subscribers), ('Publishers', publishers),
                        ('Service Servers', [(s, t) for s, t in services
                                             if '/_action/' not in s]),
                        ('Action Servers', [(s[:-len(ACTION_SERVICE)],
                                             [t[0].replace('_SendGoal', '')])
                                            for s, t in services if s.endswith(ACTION_SERVICE)]))
            for title, entries in sections:
                print(f'  {title}:')
                for topic, types in sorted(entries):
                    print(f'    {topic}: {", ".join(types)}')
    return 0
