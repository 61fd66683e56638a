"""
whip ros lifecycle get|set NODE [TRANSITION]: a managed node's state, and changing it.

`get NODE` prints the state as `ros2 lifecycle get` does ("active [3]"); `set NODE
TRANSITION` (configure, activate, deactivate, cleanup, shutdown) asks for it and prints
"Transitioning successful", or the refusal and exits 1.
"""
from ..arguments import UsageError

HELP = "a lifecycle node's state, or a transition (as ros2 lifecycle get|set)"
TRANSITIONS = ('configure', 'activate', 'deactivate', 'cleanup', 'shutdown')


def add_arguments(parser) -> None:
    """get|set NODE [TRANSITION]."""
    parser.add_argument('action', choices=('get', 'set'))
    parser.add_argument('node', help='the node, e.g. /whip_plant')
    parser.add_argument('transition', nargs='?', choices=TRANSITIONS)
    parser.add_argument('--timeout', type=float, default=10.0, help='s to wait (default 10)')


def main(args) -> int:
    """Print the state, or change it."""
    from lifecycle_msgs.srv import ChangeState, GetAvailableTransitions, GetState
    from whip_common.services import call, ServiceFailed

    from ..ros_client import ros_node
    if args.action == 'set' and not args.transition:
        raise UsageError(f'set needs a transition: one of {", ".join(TRANSITIONS)}')
    name = args.node if args.node.startswith('/') else '/' + args.node
    with ros_node('whip_ros_lifecycle') as node:
        get_state = node.create_client(GetState, f'{name}/get_state')
        try:
            state = call(get_state, GetState.Request(), args.timeout, 1.0).current_state
        except ServiceFailed:
            raise RuntimeError(f'{name} answers no lifecycle get_state: is it running and a '
                               'lifecycle node? (start the system with whip up)') from None
        if args.action == 'get':
            print(f'{state.label} [{state.id}]')
            return 0
        available = call(node.create_client(GetAvailableTransitions,
                                            f'{name}/get_available_transitions'),
                         GetAvailableTransitions.Request(), args.timeout, 1.0)
        matching = [t.transition for t in available.available_transitions
                    if t.transition.label.split('_')[0] == args.transition or
                    t.transition.label == args.transition]
        if not matching:
            raise RuntimeError(f'{name} is {state.label}: {args.transition} is not one of its '
                               'transitions now')
        answer = call(node.create_client(ChangeState, f'{name}/change_state'),
                      ChangeState.Request(transition=matching[0]), args.timeout)
        if not answer.success:
            raise RuntimeError(f'{name} refused to {args.transition} (see its log)')
        print('Transitioning successful')
    return 0
