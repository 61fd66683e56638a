"""
A peer on the domain against the nodes' own surfaces: services, lifecycle, the URDF.

Each attack is a process of its own (tests/hostile_peer.py) or calls from the test's node,
against the system's nodes as `whip up` starts them; after each, an episode's result is
the in-process one, or the attack is refused and named, and the nodes live.
"""
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
import os
import subprocess
import threading
import time

from helpers import answered, from_the_executor, interrupt, outcome, Peer, wait_for_joint_states
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState, GetState
import pytest
from rcl_interfaces.srv import GetParameters
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.movement_message import to_message
from whip_common.services import call, lifecycle_state, REQUEST_QOS, ServiceFailed
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_msgs.srv import RunEpisode
from whip_optimizer.node_episodes import NodeEpisodes
from whip_search.episode import EpisodeRunner
from whip_tools.ros_client import ros_node

PERIOD = 0.001
MOVEMENT = Movement.from_params(TABLE1[3])
TARGET = target_position(3)
MANAGED = ('whip_plant', 'impedance_controller')


def node_parameters(output_dir):
    return {'whip_plant': {'control_period': PERIOD}}


@pytest.fixture(scope='module')
def in_process():
    return outcome(EpisodeRunner(control_period=PERIOD).run(MOVEMENT, TARGET))


def test_forged_movements_every_20_ms_are_refused_and_change_no_result(nodes, episodes,
                                                                       in_process):
    with Peer('forged-movements', '--seconds', '8') as peer:
        results = [outcome(episodes.run(MOVEMENT, TARGET)) for _ in range(3)]
        sent = peer.finish()
    refused = int(peer.said.split('refused ')[1].split()[0])
    assert results == [in_process] * 3
    assert sent > 100 and refused == sent, peer.said
    assert not nodes.dead()


@pytest.mark.parametrize('node', MANAGED)
def test_an_unavailable_transition_is_refused_and_the_node_lives(nodes, client, episodes,
                                                                 in_process, node):
    change = client.create_client(ChangeState, f'/{node}/change_state')
    try:
        for transition in (99, Transition.TRANSITION_CONFIGURE):      # configure: active
            answer = call(change, ChangeState.Request(transition=Transition(id=transition)),
                          10.0)
            assert not answer.success, transition
    finally:
        client.destroy_client(change)
    assert lifecycle_state(client, f'/{node}') == 'active' and not nodes.dead()
    assert outcome(episodes.run(MOVEMENT, TARGET)) == in_process


BURST = 500


@pytest.mark.parametrize('node', MANAGED)
def test_a_burst_of_lifecycle_and_parameter_calls_gets_an_answer_each(nodes, client, episodes,
                                                                      in_process, node):
    get_state = client.create_client(GetState, f'/{node}/get_state', qos_profile=REQUEST_QOS)
    change = client.create_client(ChangeState, f'/{node}/change_state',
                                  qos_profile=REQUEST_QOS)
    parameters = client.create_client(GetParameters, f'/{node}/get_parameters',
                                      qos_profile=REQUEST_QOS)
    clients = (get_state, change, parameters)
    bad = ChangeState.Request(transition=Transition(id=99))
    asked = GetParameters.Request(names=['use_sim_time'])
    try:
        assert all(c.wait_for_service(10.0) for c in clients)
        calls = from_the_executor(client, lambda: [
            call for _ in range(BURST)
            for call in (get_state.call_async(GetState.Request()), change.call_async(bad),
                         parameters.call_async(asked))])
        assert answered(calls, 30.0) == 3 * BURST
    finally:
        for c in clients:
            client.destroy_client(c)
    states = Counter(c.result().current_state.label for c in calls[0::3])
    changes = Counter(c.result().success for c in calls[1::3])
    values = Counter(len(c.result().values) for c in calls[2::3])
    assert states == {'active': BURST} and changes == {False: BURST} and values == {1: BURST}
    assert outcome(episodes.run(MOVEMENT, TARGET)) == in_process and not nodes.dead()


LONG = 10.0     # s: Table 1's row 6 misses, so its episode runs them all (seconds of wall time)


def test_requests_during_an_episode_are_answered_at_once(nodes, client, episodes,
                                                              in_process):
    movement, target = Movement.from_params(TABLE1[6]), target_position(6)
    expected = outcome(EpisodeRunner(control_period=PERIOD, duration=LONG).run(movement,
                                                                                target))
    long_episodes = NodeEpisodes(client, timeout_s=120.0, duration=LONG)
    plant = client.create_client(RunEpisode, 'whip_plant/run_episode', qos_profile=REQUEST_QOS)
    get_state = client.create_client(GetState, 'whip_plant/get_state', qos_profile=REQUEST_QOS)
    change = client.create_client(ChangeState, 'whip_plant/change_state',
                                  qos_profile=REQUEST_QOS)
    deactivate = ChangeState.Request(transition=Transition(id=Transition.TRANSITION_DEACTIVATE))
    request = RunEpisode.Request(target=list(target), dry_run=True)
    to_message(movement, request.movement)
    clients = (plant, get_state, change)
    assert all(c.wait_for_service(10.0) for c in clients)
    with ThreadPoolExecutor(1) as pool:
        running = pool.submit(long_episodes.run, movement, target)
        try:
            wait_for_joint_states(client, 10, 30.0)
            asked = time.monotonic()
            calls, states, changes = from_the_executor(client, lambda: (
                [plant.call_async(request) for _ in range(BURST)],
                [get_state.call_async(GetState.Request()) for _ in range(BURST)],
                [change.call_async(deactivate) for _ in range(BURST)]))
            assert answered(calls + states + changes, 30.0) == 3 * BURST
            answered_s, during = time.monotonic() - asked, not running.done()
        finally:
            result = running.result(120.0)
            for c in clients:
                client.destroy_client(c)
    said = Counter(call.result().message for call in calls)
    busy = 'busy: /whip_plant is running an episode (ask again when it has answered)'
    assert set(said) <= {busy, 'a valid episode request'}, said
    assert during and said[busy] > 0, said
    assert {c.result().current_state.label for c in states} == {'active'}
    assert not any(c.result().success for c in changes)      # no deactivate mid-episode
    assert outcome(result) == expected
    assert lifecycle_state(client, '/whip_plant') == 'active'
    assert outcome(episodes.run(MOVEMENT, TARGET)) == in_process and not nodes.dead()
    print(f'{3 * BURST} requests during an episode answered in {answered_s:.2f} s: '
          f'{dict(said)}, {BURST} states, {BURST} transitions refused')


def test_a_foreign_robot_description_is_named_by_the_plant(nodes):
    log = NODE_LOGS / 'whip_plant.log'          # noqa: F821 (set by the nodes fixture)
    with Peer('description', '--rate', '2', '--seconds', '10'):
        assert wait_until(lambda: 'writes robot_description (/hostile_peer)' in
                          log.read_text(), 8.0), log.read_text()[-2000:]


def plant_state(client) -> str:
    """Return the plant's lifecycle state, '' while it has none to tell (restarting)."""
    try:
        return lifecycle_state(client, '/whip_plant')
    except ServiceFailed:
        return ''


def test_a_lifecycle_shutdown_is_reported_by_whip_up_and_respawned(isolated_ros_domain):
    domain = str((int(isolated_ros_domain) + 10) % 101 + 1)
    env = dict(os.environ, ROS_DOMAIN_ID=domain)
    up = subprocess.Popen(['whip', 'up', '--respawn', '--control-period', str(PERIOD)],
                          env=env, stderr=subprocess.PIPE, text=True)
    said = []
    try:
        assert up.stderr.readline().startswith('running')
        threading.Thread(target=lambda: said.extend(up.stderr), daemon=True).start()
        os.environ['ROS_DOMAIN_ID'], saved = domain, os.environ['ROS_DOMAIN_ID']
        try:
            with ros_node('whip_test_shutdown') as client:
                change = client.create_client(ChangeState, '/whip_plant/change_state')
                answer = call(change, ChangeState.Request(transition=Transition(
                    id=Transition.TRANSITION_ACTIVE_SHUTDOWN)), 10.0)
                assert answer.success
                assert wait_until(lambda: any('restarted' in line for line in said), 60.0), said
                assert any('shut down by a lifecycle transition' in line for line in said)
                assert wait_until(lambda: plant_state(client) == 'active', 30.0)
        finally:
            os.environ['ROS_DOMAIN_ID'] = saved
    finally:
        interrupt(up)
