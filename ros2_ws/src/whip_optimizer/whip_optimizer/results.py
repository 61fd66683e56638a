"""
Action results and the result objects of whip_search and whip_strike, both ways, one place.

The servers fill an action's result from the object the search, campaign or strike
returned (`*_into`); a client turns the result it receives back into that object
(`*_from`), so `whip` prints the same JSON, from the object's one `as_dict`, whether the
work ran in-process or over the nodes (nav2_simple_commander's thin client: the goal and
result cross ROS, the library's types are what users script against).
"""
import math

from whip_common.movement import Movement
from whip_common.movement_message import from_message, to_message
from whip_msgs.msg import TargetResult
from whip_search.campaign import CampaignResult, TargetOutcome
from whip_strike.strike import StrikeResult


def campaign_into(outcome: CampaignResult, result) -> None:
    """Fill a Campaign action result from a campaign's outcome."""
    result.evaluations, result.all_hit = outcome.evaluations, outcome.all_hit
    result.wall_s, result.replayed = outcome.wall_s, outcome.replayed
    result.per_target = [TargetResult(target=t, evaluations=o.evaluations, hit=o.hit,
                                      l_star=o.l_star, params=o.params)
                         for t, o in outcome.per_target.items()]


def campaign_from(result) -> CampaignResult:
    """Return the campaign outcome a Campaign action result carries."""
    per_target = {t.target: TargetOutcome(t.target, t.evaluations, t.hit, t.l_star,
                                          list(t.params)) for t in result.per_target}
    return CampaignResult(result.evaluations, per_target, result.wall_s,
                          stopped=not result.success, replayed=result.replayed)


def strike_into(outcome: StrikeResult, result) -> None:
    """Fill a Strike action result from a strike's outcome."""
    result.hit, result.throws, result.l_star = outcome.hit, outcome.throws, outcome.l_star
    if outcome.params:
        to_message(Movement.from_params(outcome.params), result.movement)
    result.simulated_episodes = outcome.simulated_episodes
    result.planning_s, result.wall_s = outcome.planning_s, outcome.wall_s
    result.log_path = outcome.log
    result.sensing, result.clock = outcome.sensing, outcome.clock
    result.out_of_reach = outcome.out_of_reach
    result.reach_margin_m = math.nan if outcome.reach_margin_m is None \
        else outcome.reach_margin_m
    result.deadline_misses = [d['deadline_misses'] for d in outcome.deadlines]
    result.longest_miss_run = [d['longest_miss_run'] for d in outcome.deadlines]
    result.guard_tripped = [d['guard_tripped'] for d in outcome.deadlines]


def strike_from(result, target_xyz) -> StrikeResult:
    """Return the strike outcome a Strike action result carries (at `target_xyz`)."""
    params = list(from_message(result.movement).params) if result.throws else []
    deadlines = [{'throw': k + 1, 'deadline_misses': m, 'longest_miss_run': r,
                  'guard_tripped': g} for k, (m, r, g) in enumerate(zip(
                      result.deadline_misses, result.longest_miss_run, result.guard_tripped))]
    margin = None if math.isnan(result.reach_margin_m) else result.reach_margin_m
    return StrikeResult(target=list(target_xyz), hit=result.hit, throws=result.throws,
                        l_star=result.l_star, params=params,
                        simulated_episodes=result.simulated_episodes,
                        planning_s=result.planning_s, wall_s=result.wall_s,
                        log=result.log_path, whip={}, stopped=not result.success,
                        sensing=result.sensing, clock=result.clock,
                        out_of_reach=result.out_of_reach, reach_margin_m=margin,
                        deadlines=deadlines,
                        reach_why=result.message if result.out_of_reach else '')
