"""
whip ros action send_goal ACTION TYPE [GOAL_YAML] [--feedback]: send a goal.

As `ros2 action send_goal --feedback /optimise whip_msgs/action/Optimise "{target: 3}"`:
prints the goal, whether it was accepted, each feedback (--feedback) and the result with
its status. Ctrl-C cancels the goal on the server and prints its result.
"""
import sys

from ..arguments import UsageError

HELP = 'send an action goal in YAML, print feedback and the result (ros2 action send_goal)'


def add_arguments(parser) -> None:
    """send_goal ACTION TYPE [GOAL] [--feedback]."""
    parser.add_argument('action', choices=('send_goal',))
    parser.add_argument('name', help='the action, e.g. /optimise')
    parser.add_argument('type', help='e.g. whip_msgs/action/Optimise')
    parser.add_argument('goal', nargs='?', default='', help='the goal as YAML')
    parser.add_argument('--feedback', action='store_true', help='print each feedback')


def main(args) -> int:
    """Send the goal and wait for its result."""
    from whip_common.services import ServiceFailed

    from ..ros_client import ActionGoal, ros_node
    from ..ros_messages import MessageError, to_yaml, typed_request
    try:
        kind, goal = typed_request(args.type, 'action', args.goal)
    except MessageError as error:
        raise UsageError(error) from None

    def feedback(message):
        print(f'Feedback:\n    {to_yaml(message).replace(chr(10), chr(10) + "    ")}\n',
              flush=True)
    print(f'Waiting for an action server to become available...\nSending goal:\n     '
          f'{to_yaml(goal).replace(chr(10), chr(10) + "     ")}\n', flush=True)
    with ros_node('whip_ros_action') as node:
        sender = ActionGoal(node, kind, args.name, goal, feedback if args.feedback else None,
                            report=lambda line: print(line, file=sys.stderr))
        try:
            try:
                result = sender.run()
            except KeyboardInterrupt:
                print('Canceling goal...', file=sys.stderr)
                result = sender.cancel()
        except ServiceFailed as error:
            raise RuntimeError(str(error)) from None
        finally:
            sender.destroy()
    print(f'Result:\n    {to_yaml(result).replace(chr(10), chr(10) + "    ")}\n\n'
          f'Goal finished with status: {sender.status.upper()}')
    return 0 if sender.status == 'succeeded' else 1
