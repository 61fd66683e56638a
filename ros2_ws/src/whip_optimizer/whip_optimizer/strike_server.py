"""
The optimiser node's `strike` action: a strike planned here, thrown on the plant node.

The plan runs in this process, on the optimiser's own model of the whip (an atlas and
MuJoCo, as a robot's planning computer has); the throws go to the plant and controller
nodes, and what the plant's whip_state shows of each (a motion capture) is all the
strike learns of the whip.
"""
from pathlib import Path

from whip_common.episodes import EpisodeFailed
from whip_common.output import check_name, refuse_link, shown
from whip_common.targets import target_position
from whip_msgs.action import Strike as StrikeAction
from whip_strike.atlas import Atlas, default_atlas_path
from whip_strike.strike import MAX_THROWS, Strike, THROW_LIMIT

from .goal_server import cancelled, GoalServer, requested_log, requested_period
from .node_throws import NodeThrows
from .results import strike_into

ATLAS_SUFFIX = '.npz'


def strike_server(node) -> GoalServer:
    """Return the `strike` action server of the optimiser node."""
    return GoalServer(node, StrikeAction, 'strike', lambda goal, result:
                      run_strike(node, goal, result))


def run_strike(node, goal_handle, result) -> None:
    """Run one strike goal over the first plant and controller pair; fill `result`."""
    request = goal_handle.request

    def feedback(record, best_throw):
        goal_handle.publish_feedback(StrikeAction.Feedback(
            throws=record['throw'], l_star=record['l_star'], hit=record['hit'],
            best_l_star=best_throw[1]['l_star'], simulated_episodes=strike.simulated_episodes))

    try:
        settings = node.settings()
        xyz, max_throws = _check(request)
        log_path = requested_log(request, settings['output_dir'], 'strike')
        atlas = Atlas.read(_atlas_path(request.atlas, settings['output_dir']))
        throws = NodeThrows(node.pair_episodes(settings, request.control_period,
                                               realtime_factor=0.0))
    except (ValueError, EpisodeFailed) as error:
        result.success, result.message = False, f'request refused: {error}'
        return
    try:
        strike = Strike(target=xyz, plant=throws, atlas=atlas, max_throws=max_throws,
                        log_path=log_path, resume=request.resume,
                        workers=settings['planning_workers'])
    except ValueError as error:
        throws.destroy()
        result.success, result.message = False, f'request refused: {error}'
        return
    result.log_path = str(strike.log_path)
    node.get_logger().info(f'strike at {xyz}, at most {max_throws} throws, log '
                           f'{strike.log_path}')
    try:
        outcome = strike.run(on_throw=feedback, should_stop=cancelled(node, goal_handle))
    finally:
        throws.destroy()
    strike_into(outcome, result)
    result.success = not outcome.stopped
    ending = 'hit' if outcome.hit else f'no hit (best L* {outcome.l_star:.4f} m)'
    result.message = (f'{"canceled" if outcome.stopped else "done"}: {ending} after '
                      f'{outcome.throws} throws, {outcome.simulated_episodes} simulated '
                      'episodes')
    if outcome.out_of_reach:
        result.message = f'out of reach: {outcome.reach_why}'
    node.get_logger().info(result.message)


def _check(request):
    """(target xyz, max throws) of a request, or ValueError."""
    xyz = tuple(request.target_xyz) if request.target == 0 else int(request.target)
    xyz = target_position(xyz)              # ValueError with the reason if it is not one
    max_throws = request.max_throws or MAX_THROWS
    if max_throws > THROW_LIMIT:
        raise ValueError(f'max_throws {max_throws} exceeds {THROW_LIMIT}')
    requested_period(request.control_period)
    return xyz, max_throws


def _atlas_path(name: str, output_dir) -> Path:
    """Return the atlas a request names inside output_dir ('' the installed one)."""
    if not name:
        return default_atlas_path()
    check_name(name, 'atlas', ATLAS_SUFFIX)
    path = Path(output_dir) / name
    refuse_link(path, 'atlas')
    if not path.is_file():
        raise ValueError(f'no atlas {shown(name)} in the output directory')
    return path
