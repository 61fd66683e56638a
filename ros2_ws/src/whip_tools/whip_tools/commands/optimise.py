"""
whip optimise: send a goal to the running optimiser node's `optimise` action.

Ask the whip_optimizer node (started by `whip up`) to search a strike through its
`optimise` action: a progress bar from its feedback; Ctrl-C cancels the search on the
server and prints the best movement so far. One search at a time: a goal sent while another
search runs is refused.
"""
import sys

from .. import arguments
from ..progress import SearchProgress

HELP = "send a goal to the running optimiser node's `optimise` action"


def add_search_options(parser, default_period_help: str, record: str = 'none') -> None:
    """Return the options of a search through the optimiser node (optimise and demo)."""
    parser.add_argument('--target', type=arguments.target, default=3,
                        help='study target 1-6, or x,y,z in metres (default 3)')
    arguments.add_budget(parser)
    parser.add_argument('--backend', choices=['nodes', 'inprocess'], default='nodes',
                        help='where the optimiser runs episodes (default nodes)')
    parser.add_argument('--control-period', type=arguments.control_period, default=None,
                        metavar='SECONDS', help=default_period_help)
    parser.add_argument('--record', choices=['none', 'best', 'all'], default=record,
                        help="record a bag in runs/: the best movement's episode, or every "
                        f'episode (default {record})')
    parser.add_argument('--bag-name', help='name of the bag inside runs/ (not a path)')
    arguments.add_log_name(parser, 'evaluation')
    parser.add_argument('--resume', action='store_true',
                        help='continue the interrupted search of --log-name')
    parser.add_argument('--json', action='store_true',
                        help='end with one JSON line with the keys of `whip reproduce`')
    parser.add_argument('--wait', type=arguments.positive_float, default=30.0, metavar='SECONDS',
                        help="how long to wait for the optimiser's action before giving up "
                        '(default 30)')
    arguments.add_optimiser_options(parser)


def add_arguments(parser) -> None:
    """Return the options of `whip optimise`."""
    add_search_options(parser, 'control period of the episodes (default: the plant parameter)')


def goal_of(args):
    """Return the action goal (the service request's fields) that `args` ask for."""
    from whip_msgs.action import Optimise
    goal = Optimise.Goal(max_evaluations=args.max_evaluations, backend=args.backend,
                         control_period=args.control_period or 0.0,
                         record='' if args.record == 'none' else args.record,
                         bag_name=args.bag_name or '', log_name=args.log_name or '',
                         resume=args.resume, optimiser=args.optimiser, seed=args.seed,
                         primitive=args.primitive)
    if isinstance(args.target, int):
        goal.target = args.target
    else:
        goal.target, goal.target_xyz = 0, list(args.target)
    return goal


def main(args) -> int:
    """Send the goal; feedback as a progress bar; Ctrl-C cancels it on the server."""
    from whip_common.services import ServiceFailed

    from ..ros_client import OptimiseGoal, ros_node
    progress = SearchProgress(args.max_evaluations)
    interrupted = False
    try:
        with ros_node() as node:
            goal = OptimiseGoal(node, goal_of(args), on_feedback=progress,
                                server_timeout_s=args.wait,
                                report=lambda line: _report(progress, line))
            try:
                answer = goal.run()
            except KeyboardInterrupt:
                interrupted = True
                progress.close()
                print('whip optimise: cancelling the search on the server ...', file=sys.stderr)
                answer = goal.cancel()
            finally:
                goal.destroy()
    except ServiceFailed as error:
        print(f'whip optimise: {error}', file=sys.stderr)
        return 1
    finally:
        progress.close()
    if answer.log_path:
        print(f'evaluation log: {answer.log_path}', file=sys.stderr)
    if interrupted:
        print(f'whip optimise: {answer.message or "canceled"}', file=sys.stderr)
        if answer.evaluations:
            arguments.report_search(args, answer, cancelled=True)
        return 130
    if not answer.success:
        print(f'whip optimise: {answer.message}', file=sys.stderr)
        return 1
    if answer.bag_path:
        print(f'bag of the {"best episode" if args.record == "best" else "search"}: '
              f'{answer.bag_path}', file=sys.stderr)
    arguments.report_search(args, answer)
    return 0


def _report(progress, line: str) -> None:
    """Return a line about the system (a node stopped or came back), on its own line of stderr."""
    progress.close()
    print(f'whip optimise: {line}', file=sys.stderr)
