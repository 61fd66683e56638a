"""
whip strike: a strike at any target, planned in simulation, adapted on the plant.

Plan a movement to the target on the study's model (the atlas's nearest passes, then Newton
steps on the sweep), throw it on the plant, and after a miss identify the whip from what
the motion capture saw (whip_state) and plan again on it, until a hit or --max-throws. The
plant is in this process (--whip FILE: a whip the planner does not know) or the running
plant node (--backend nodes: the optimiser's /strike action, over `whip up --whip FILE`).
Simulated episodes and throws are counted and logged apart, in one log. The JSON (last
line) has target, hit, throws, l_star, params, simulated_episodes, planning_s, wall_s, log.
"""
from pathlib import Path
import sys

from .. import arguments
from ..arguments import UsageError

HELP = 'strike any target: plan in simulation, then throw and adapt on the plant'


def add_arguments(parser) -> None:
    """Return the options of `whip strike`."""
    parser.add_argument('--target', type=arguments.target, required=True,
                        help='study target 1-6, or x,y,z in metres (shoulder frame)')
    parser.add_argument('--atlas', metavar='FILE', help='the atlas to plan from (default: '
                        'the one installed with whip_strike; `whip atlas build` makes one)')
    arguments.add_whip_option(parser)
    parser.add_argument('--backend', choices=['inprocess', 'nodes'], default='inprocess',
                        help='inprocess: a plant in this process (with --whip); nodes: the '
                        "running system's /strike action")
    parser.add_argument('--max-throws', type=arguments.budget, default=10,
                        help='throws on the plant at most (default 10)')
    arguments.add_run_options(parser, 'strike')
    parser.add_argument('--workers', type=arguments.budget, default=1,
                        help="planning processes: a gradient's simulated episodes, and the "
                        'throws a whip is fitted to, side by side (default 1; the plans, '
                        'throws and log are the same with any number, in-process only)')
    parser.add_argument('--mocap', action='store_true',
                        help='see the in-process throws through the motion capture stand-in '
                        '(markers at 240 Hz with its default noise, dropouts and seed, as '
                        '`whip up --mocap` does over the nodes) instead of every node')
    parser.add_argument('--json', action='store_true', help='end with one JSON line (target, '
                        'hit, throws, l_star, params, simulated_episodes, planning_s, wall_s, '
                        'log, sensing, clock, out_of_reach, reach_margin_m; deadlines on the '
                        'wall clock)')


def main(args) -> int:
    """Strike and print the outcome."""
    arguments.check_log(args, 'strike')
    summary = arguments.summary_of(args, _in_process, _over_the_nodes)
    if summary['out_of_reach']:
        print(f'whip strike: out of reach: {summary["reach_why"]}', file=sys.stderr)
        return 1
    if not args.json:
        ending = 'hit' if summary['hit'] else f'no hit (best L* {summary["l_star"]:.4f} m)'
        print(f'target {args.target}: {ending} after {summary["throws"]} throws and '
              f'{summary["simulated_episodes"]} simulated episodes '
              f'({summary["planning_s"]:.0f} s planning), {summary["wall_s"]:.0f} s '
              f'(log {summary["log"]})')
    return 0 if summary['throws'] else 1


def _in_process(args) -> dict:
    from whip_mocap.capture import CaptureSettings
    from whip_strike.atlas import Atlas, default_atlas_path
    from whip_strike.simulator import SimulatedPlant
    from whip_strike.strike import Strike
    atlas = Atlas.read(args.atlas or default_atlas_path())
    plant = SimulatedPlant(arguments.whip_of(args), args.control_period,
                           mocap=CaptureSettings() if args.mocap else None)
    strike = Strike(target=args.target, plant=plant, atlas=atlas, max_throws=args.max_throws,
                    log_path=args.log, resume=args.resume, workers=args.workers)
    return strike.run(on_throw=lambda record, best: _print_throw(
        record['throw'], record['l_star'], record['hit'], best[1]['l_star'])).as_dict()


def _over_the_nodes(args) -> dict:
    """Send the /strike goal; its result as the in-process strike's JSON object."""
    from whip_common.services import ServiceFailed
    from whip_msgs.action import Strike

    from ..ros_client import ActionGoal, ros_node
    if args.whip:
        raise UsageError("--whip is for the in-process plant; the nodes' whip is the "
                         "plant's whip_* parameters (whip up --whip FILE)")
    if args.workers != 1:
        raise UsageError('--workers is for the in-process strike; the optimiser node plans '
                         'on its planning_workers parameter')
    if args.mocap:
        raise UsageError('--mocap is for the in-process plant; over the nodes a strike sees '
                         'the motion capture whenever one is up (whip up --mocap)')
    for option, value in (('--atlas', args.atlas), ('--log', args.log)):
        if value and Path(value).name != value:
            raise UsageError(f"{option} with --backend nodes names a file in the optimiser's "
                             'output_dir (a name, not a path)')
    xyz = [] if isinstance(args.target, int) else list(args.target)
    goal = Strike.Goal(target=args.target if isinstance(args.target, int) else 0,
                       target_xyz=xyz, max_throws=args.max_throws, atlas=args.atlas or '',
                       control_period=args.control_period or 0.0,
                       log_name=args.log or '', resume=args.resume)
    try:
        with ros_node() as node:
            action = ActionGoal(node, Strike, 'strike', goal, on_feedback=lambda f: _print_throw(
                f.throws, f.l_star, f.hit, f.best_l_star), report=lambda line: print(
                    f'whip strike: {line}', file=sys.stderr))
            try:
                answer = action.run()
            except KeyboardInterrupt:
                print('whip strike: cancelling the strike on the server ...', file=sys.stderr)
                answer = action.cancel()
            finally:
                action.destroy()
    except ServiceFailed as error:
        raise RuntimeError(str(error)) from None
    if not answer.success and not answer.throws and not answer.out_of_reach:
        raise RuntimeError(answer.message)
    if not answer.success:
        print(f'whip strike: {answer.message}', file=sys.stderr)
    from whip_common.targets import target_position
    from whip_optimizer.results import strike_from
    return strike_from(answer, target_position(args.target)).as_dict()


def _print_throw(throw, l_star, hit, best) -> None:
    outcome = 'hit' if hit else f'miss, L* {l_star:.4f} m'
    print(f'throw {throw}: {outcome} (best {best:.4f} m)', file=sys.stderr, flush=True)
