"""
whip campaign: learn several targets in one run, each from what the earlier ones found.

Search one target from nothing (DIRECT-L), then each next one from the strike of the
nearest target already found, with BOBYQA (a local trust-region method whose first throw is
that strike), DIRECT-L only if that fails. The seed orders the near targets; each far
target follows its near partner. Every evaluation goes into one log, and --resume continues
an interrupted campaign. The JSON (the last line) has evaluations, per_target (keyed by
target: evaluations, hit, l_star, params) and all_hit.
"""
import sys

from .. import arguments
from ..arguments import UsageError
from ..progress import SearchProgress

HELP = 'learn several targets in one run (warm starts from the strikes found so far)'


def add_arguments(parser) -> None:
    """Return the options of `whip campaign`."""
    parser.add_argument('--targets', type=arguments.study_target, nargs='+',
                        default=[1, 2, 3, 4, 5, 6], metavar='T',
                        help='study targets 1-6 (default all six)')
    parser.add_argument('--seed', type=arguments.seed, default=1,
                        help='orders the near targets (default 1)')
    parser.add_argument('--max-evaluations', type=arguments.budget, default=None,
                        help="the whole campaign's budget (default 600 per target)")
    parser.add_argument('--backend', choices=['inprocess', 'nodes'], default='inprocess',
                        help='inprocess: episodes in this process; nodes: an action goal to '
                        'the running optimiser node, over the plant and controller nodes')
    parser.add_argument('--control-period', type=arguments.control_period, default=None,
                        metavar='SECONDS', help='control period of the episodes (default: '
                        "the physics step in-process, the plant's parameter with nodes)")
    parser.add_argument('--log', help='campaign log path (in-process; JSON lines)')
    arguments.add_log_name(parser, 'campaign')
    parser.add_argument('--resume', action='store_true',
                        help='continue the interrupted campaign of --log (or --log-name)')
    parser.add_argument('--json', action='store_true',
                        help='end with one JSON line: evaluations, per_target, all_hit, order, '
                        'wall_s, replayed, log')


def main(args) -> int:
    """Run the campaign and print its outcome."""
    if len(set(args.targets)) != len(args.targets):
        raise UsageError(f'--targets names a target twice: {args.targets}')
    summary = arguments.summary_of(args, _in_process, _over_the_nodes)
    if not args.json:
        hits = sum(t['hit'] for t in summary['per_target'].values())
        print(f'campaign over targets {" ".join(map(str, summary["order"]))}: '
              f'{summary["evaluations"]} evaluations, {hits}/{len(summary["per_target"])} '
              f'hit, {summary["wall_s"]:.0f} s (log {summary["log"]})')
        for target in summary['order']:
            outcome = summary['per_target'][str(target)]
            ending = 'hit' if outcome['hit'] else f'miss (L* {outcome["l_star"]:.4f} m)'
            print(f'  target {target}: {outcome["evaluations"]} evaluations, {ending}')
    return 0 if summary['per_target'] else 1


def _in_process(args) -> dict:
    from whip_search.campaign import Campaign
    from whip_search.pool import in_process_episodes
    arguments.check_log(args, 'campaign')
    budget = args.max_evaluations or 600 * len(args.targets)
    progress = SearchProgress(budget)
    try:
        with in_process_episodes(args.control_period) as episodes:
            campaign = Campaign(targets=args.targets, episodes=episodes, seed=args.seed,
                                budget=args.max_evaluations, log_path=args.log,
                                resume=args.resume)
            result = campaign.run(on_evaluation=lambda target, evaluation: progress(evaluation))
    finally:
        progress.close()
    return {**result.as_dict(), 'log': str(campaign.log_path)}


def _over_the_nodes(args) -> dict:
    from whip_common.services import ServiceFailed
    from whip_msgs.action import Campaign

    from ..ros_client import ActionGoal, ros_node
    goal = Campaign.Goal(targets=list(args.targets), seed=args.seed,
                         max_evaluations=args.max_evaluations or 0,
                         control_period=args.control_period or 0.0,
                         log_name=args.log_name or '', resume=args.resume)
    budget = args.max_evaluations or 600 * len(args.targets)
    progress = SearchProgress(budget)
    try:
        with ros_node() as node:
            action = ActionGoal(node, Campaign, 'campaign', goal,
                                on_feedback=lambda f: progress(_evaluation(f)))
            try:
                answer = action.run()
            except KeyboardInterrupt:
                progress.close()
                print('whip campaign: cancelling the campaign on the server ...',
                      file=sys.stderr)
                answer = action.cancel()
            finally:
                action.destroy()
    except ServiceFailed as error:
        raise RuntimeError(str(error)) from None
    finally:
        progress.close()
    if not answer.success:
        print(f'whip campaign: {answer.message}', file=sys.stderr)
    from whip_optimizer.results import campaign_from
    return {**campaign_from(answer).as_dict(), 'log': answer.log_path}


def _evaluation(feedback):
    from whip_search.search import Evaluation
    return Evaluation(feedback.evaluation, [], feedback.l_star, feedback.hit,
                      feedback.elapsed_s)
