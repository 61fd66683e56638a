"""The plant on the wall clock: deadline misses, held torques, latency, real-time factor."""
import json
import subprocess

import pytest
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from whip_common.study import TABLE1
from whip_common.movement import Movement
from whip_common.services import call
from whip_optimizer.episode import EpisodeRunner
from whip_optimizer.node_episodes import NodeEpisodes
from whip_common.targets import target_position
from whip_tools.launcher import LOCKSTEP_PAIR, NodeProcesses
from whip_tools.ros_client import ros_node

PERIOD = 1e-3
KEYS = ('deadline_misses', 'latency_p50_us', 'latency_p99_us', 'real_time_factor', 'l_star')


@pytest.fixture(scope='module')
def client(isolated_ros_domain, tmp_path_factory):
    with NodeProcesses(nodes=LOCKSTEP_PAIR, log_dir=tmp_path_factory.mktemp('rt-logs')), \
            ros_node('whip_realtime_test') as node:
        yield node


def test_whip_episode_in_real_time_reports_deadlines_and_keeps_the_wall_clock(client):
    # A held posture runs the whole 2.1 s whatever the misses (a strike can end early or,
    # with late torques, go unstable: row 6 does at times).
    held = [*TABLE1[6][:4], *TABLE1[6][:4], 1.0]
    run = subprocess.run(['whip', 'episode', '--backend', 'nodes', '--realtime', '1.0',
                          '--control-period', str(PERIOD), '--target', '6', '--json',
                          '--params', *map(str, held)],
                         capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert all(key in result for key in KEYS), result
    assert result['latency_p50_us'] > 0
    assert result['latency_p50_us'] <= result['latency_p99_us'] <= result['latency_max_us']
    assert result['steps'] == 21001 and not result['unstable']
    assert abs(result['wall_s'] - 2.1) <= 0.05 * 2.1, result                  # within 5%
    assert abs(result['real_time_factor'] - 1.0) <= 0.05


def set_controller(client, name, value):
    service = client.create_client(SetParameters, '/impedance_controller/set_parameters')
    request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
    try:
        assert call(service, request, 10.0).results[0].successful
    finally:
        client.destroy_client(service)


def test_a_slow_controller_misses_deadlines_and_the_held_torques_change_the_strike(client):
    movement, xyz = Movement.from_params(TABLE1[3]), target_position(3)
    lockstep = EpisodeRunner(control_period=PERIOD).run(movement, xyz)
    set_controller(client, 'answer_delay', 2 * PERIOD)       # every answer two ticks late
    try:
        late = NodeEpisodes(client, control_period=PERIOD, realtime_factor=1.0).run(movement,
                                                                                    xyz)
    finally:
        set_controller(client, 'answer_delay', 0.0)
    ticks = -(-late.steps // round(PERIOD / 1e-4))
    assert late.deadline_misses >= 0.9 * ticks, (late.deadline_misses, ticks)
    assert lockstep.hit and (late.l_star, late.closest_time) != (lockstep.l_star,
                                                                 lockstep.closest_time)
    again = NodeEpisodes(client, control_period=PERIOD).run(movement, xyz)   # lockstep
    assert (again.l_star, again.steps) == (lockstep.l_star, lockstep.steps)
