"""The /strike action over the real nodes: the in-process strike's throws, cancel, refusals."""
import math
import threading
import time

from helpers import one_movement_atlas, strike_over_the_nodes, untimed
import pytest
from whip_msgs.action import Strike as StrikeAction
from whip_search.evaluation_log import read_log
from whip_strike.simulator import SimulatedPlant, whip_of
from whip_strike.strike import Strike
from whip_tools.ros_client import ActionGoal

PERIOD = 0.001            # s: 1 kHz keeps the episodes short
DURATION = 1.2            # s: Table 1's target 3 strike passes its target before
FACTORS = {'link_length': 1.04, 'node_mass': 1.1}    # the plant's whip, not the model
TARGET = (1.05, 0.92, 1.42)
ATLAS = 'tiny-atlas.npz'


def node_parameters(output_dir):
    whip = whip_of(FACTORS)
    return {'whip_plant': {'control_period': PERIOD, 'episode_duration': DURATION,
                           'whip_node_mass': whip.node_mass,
                           'whip_link_length': whip.link_length},
            'whip_optimizer': {'planning_workers': 2}}   # the serial strike's plans still


@pytest.fixture(scope='module')
def atlas(output_dir):
    """Return an atlas of one movement (Table 1's target 3), in the optimiser's output_dir."""
    return one_movement_atlas(output_dir / ATLAS, PERIOD, DURATION)



def test_a_strike_over_the_nodes_throws_what_the_in_process_strike_throws(
        nodes, client, atlas, output_dir, tmp_path):
    here = Strike(target=TARGET, plant=SimulatedPlant(whip_of(FACTORS), PERIOD, DURATION),
                  atlas=atlas, max_throws=4, log_path=tmp_path / 'here.jsonl').run()
    assert here.hit and here.throws >= 2        # a miss, then a hit on the identified whip
    there, progress = strike_over_the_nodes(TARGET, ATLAS, 'there.jsonl')
    for key in ('hit', 'throws', 'l_star', 'params', 'simulated_episodes'):
        assert there[key] == here.as_dict()[key], key
    assert progress.count('throw ') == here.throws
    settings_here, records_here = read_log(tmp_path / 'here.jsonl')
    settings_there, records_there = read_log(output_dir / 'there.jsonl')
    assert {**settings_there, 'backend': 'inprocess'} == settings_here
    assert untimed(records_there) == untimed(records_here)    # frames, fits, provenance too
    assert all('frames' in r for r in records_there if r['kind'] == 'throw')
    throws = [r for r in records_there if r['kind'] == 'throw']
    assert len(throws) == here.throws and throws[0]['planned_on']['link_length'] == 1.0
    assert throws[-1]['planned_on']['link_length'] == pytest.approx(1.04, rel=1e-9)


def test_a_strike_is_cancelled_within_one_episode(nodes, client, atlas):
    goal = StrikeAction.Goal(target_xyz=list(TARGET), atlas=ATLAS, max_throws=4)
    action = ActionGoal(client, StrikeAction, 'strike', goal)
    answers = []
    worker = threading.Thread(target=lambda: answers.append(action.run(120.0)))
    try:
        worker.start()
        deadline = time.monotonic() + 30.0
        while action._handle is None and time.monotonic() < deadline:   # accepted: planning
            time.sleep(0.05)
        time.sleep(1.0)
        asked = time.monotonic()
        result = action.cancel(30.0)
        waited = time.monotonic() - asked
    finally:
        worker.join(60.0)
        action.destroy()
    assert action.status == 'canceled' and not result.success, result.message
    assert waited < 3 * DURATION, waited          # one planning episode, and the answer
    assert 'canceled' in result.message and result.throws <= 1


@pytest.mark.parametrize('goal, reason', [
    ({'target_xyz': [math.nan, 0.0, 1.0]}, 'finite'),
    ({'target': 9}, 'targets 1-6'),
    ({'target': 3, 'atlas': '../etc/x.npz'}, 'a name, not a path'),
    ({'target': 3, 'atlas': 'missing.npz'}, 'no atlas'),
    ({'target': 3, 'log_name': '/tmp/x.jsonl'}, 'a name, not a path'),
    ({'target': 3, 'resume': True}, 'resume needs'),
    ({'target': 3, 'max_throws': 5000}, 'exceeds'),
])
def test_a_malformed_strike_goal_is_refused_with_its_reason(nodes, client, goal, reason):
    action = ActionGoal(client, StrikeAction, 'strike', StrikeAction.Goal(**goal))
    try:
        result = action.run(30.0)
    finally:
        action.destroy()
    assert not result.success and result.message.startswith('request refused')
    assert reason in result.message, result.message
