"""The optimiser node's `campaign` action: several targets over the plant and controller."""
import time

from whip_common.episodes import EpisodeFailed
from whip_common.study import TARGETS
from whip_msgs.action import Campaign as CampaignAction
from whip_search.campaign import Campaign

from .goal_server import cancelled, GoalServer, requested_log, requested_period
from .results import campaign_into


def campaign_server(node) -> GoalServer:
    """Return the `campaign` action server of the optimiser node."""
    return GoalServer(node, CampaignAction, 'campaign', lambda goal, result:
                      run_campaign(node, goal, result))


def run_campaign(node, goal_handle, result) -> None:
    """Run one campaign goal over the first plant and controller pair; fill `result`."""
    request, start = goal_handle.request, time.perf_counter()
    hits = set()

    def feedback(target, evaluation):
        if evaluation.hit:
            hits.add(target)
        goal_handle.publish_feedback(CampaignAction.Feedback(
            evaluation=evaluation.number, target=target, l_star=evaluation.l_star,
            hit=evaluation.hit, targets_hit=sorted(hits), elapsed_s=time.perf_counter() - start))

    try:
        settings = node.settings()
        if not request.targets:
            raise ValueError(f'name the targets of the campaign (study targets {min(TARGETS)}-'
                             f'{max(TARGETS)})')
        period = requested_period(request.control_period)
        log_path = requested_log(request, settings['output_dir'], 'campaign')
        episodes = node.pair_episodes(settings, period)
        campaign = Campaign(targets=list(request.targets), episodes=episodes,
                            seed=request.seed or 1, budget=request.max_evaluations or None,
                            log_path=log_path, resume=request.resume)
    except (ValueError, EpisodeFailed) as error:
        result.success, result.message = False, f'request refused: {error}'
        return
    result.log_path = str(campaign.log_path)
    node.get_logger().info(f'campaign over targets {campaign.order}, seed {campaign.seed}, '
                           f'log {campaign.log_path}')
    outcome = campaign.run(feedback, cancelled(node, goal_handle))
    campaign_into(outcome, result)
    result.success = not outcome.stopped
    hit = sum(o.hit for o in outcome.per_target.values())
    result.message = (f'{"canceled" if outcome.stopped else "done"} after '
                      f'{outcome.evaluations} evaluations: {hit}/{len(campaign.order)} hit')
    node.get_logger().info(result.message)
