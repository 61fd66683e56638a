"""
The plant on the wall clock: misses, held torques, latency, the guard, forward commands.

And the driver's real-time setup of plant and controller.
"""
import json
import os
import subprocess
import sys
import time

from helpers import set_parameter
import pytest
from whip_common.episodes import EpisodeFailed
from whip_common.movement import Movement
from whip_common.services import call
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_optimizer.node_episodes import NodeEpisodes
from whip_search.episode import EpisodeRunner
from whip_tools.launcher import LOCKSTEP_PAIR, NodeProcesses
from whip_tools.launcher import node_parameters as realtime_setup
from whip_tools.ros_client import ros_node

pytestmark = pytest.mark.alone     # misses and latency on the wall clock

PERIOD = 1e-3
KEYS = ('deadline_misses', 'longest_miss_run', 'latency_p50_us', 'latency_p99_us',
        'latency_p999_us', 'real_time_factor', 'l_star')
GUARD = 5           # max_consecutive_misses of the guard test
# The plant's guard for the other tests, which need whole episodes whatever the misses (on
# this 2-vCPU VM a run of 21 happens now and then: the guard's default would end them).
NO_GUARD = 100000


STARTED_NODES = LOCKSTEP_PAIR


def node_parameters(output_dir):
    """Plant and controller with a driver's real-time setup (whip up --realtime's)."""
    parameters = realtime_setup(realtime=1.0)
    parameters['whip_plant']['realtime_factor'] = 0.0          # lockstep unless asked
    parameters['whip_plant']['max_consecutive_misses'] = NO_GUARD
    return parameters


def fifo_permitted() -> bool:
    """Whether a process here may use SCHED_FIFO (root, or CAP_SYS_NICE / an rtprio limit)."""
    probe = subprocess.run([sys.executable, '-c', 'import os; os.sched_setscheduler(0, '
                            'os.SCHED_FIFO, os.sched_param(1))'], capture_output=True)
    return probe.returncode == 0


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
    # Latency is that of the answers in time: on a loaded machine there may be none (every
    # tick after the handshake, 2,099 or more, missed).
    assert result['latency_p50_us'] > 0 or result['deadline_misses'] >= 2099
    assert result['latency_p50_us'] <= result['latency_p99_us'] <= result['latency_max_us']
    assert result['steps'] == 21001 and not result['unstable']
    # The ticks keep the wall clock: never ahead of it (the factor is measured over them;
    # wall_s is the whole call, the plant's reset and the wait for the first answer too).
    # How close to 1.0 the factor stays is a speed, measured by `whip bench realtime`: on a
    # loaded 2-vCPU machine the physics alone falls behind.
    summary = {key: result[key] for key in (*KEYS, 'wall_s', 'latency_max_us', 'physics_us',
                                            'publish_us')}
    assert 0.0 < result['real_time_factor'] <= 1.01, summary
    assert result['wall_s'] >= 0.99 * 2.1, summary


def set_and_check(client, node, name, value):
    assert set_parameter(client, node, name, value).successful, (node, name, value)


def set_controller(client, name, value):
    set_and_check(client, 'impedance_controller', name, value)


def test_a_slow_controller_misses_deadlines_and_the_held_torques_change_the_strike(client):
    movement, xyz = Movement.from_params(TABLE1[3]), target_position(3)
    lockstep = EpisodeRunner(control_period=PERIOD).run(movement, xyz)
    set_controller(client, 'answer_delay', 2 * PERIOD)       # every answer two ticks late
    try:
        late = NodeEpisodes(client, control_period=PERIOD, realtime_factor=1.0).run(movement,
                                                                                    xyz)
    finally:
        set_controller(client, 'answer_delay', 0.0)
        set_and_check(client, 'whip_plant', 'max_consecutive_misses', NO_GUARD)
    ticks = -(-late.steps // round(PERIOD / 1e-4))
    assert late.deadline_misses >= 0.9 * ticks, (late.deadline_misses, ticks)
    assert lockstep.hit and (late.l_star, late.closest_time) != (lockstep.l_star,
                                                                 lockstep.closest_time)
    again = NodeEpisodes(client, control_period=PERIOD).run(movement, xyz)   # lockstep
    assert (again.l_star, again.steps) == (lockstep.l_star, lockstep.steps)


def test_a_slow_controller_is_stopped_by_the_guard_within_its_run_length(client):
    movement, xyz = Movement.from_params(TABLE1[6]), target_position(6)
    set_controller(client, 'answer_delay', 2 * PERIOD)
    set_and_check(client, 'whip_plant', 'max_consecutive_misses', GUARD)
    episodes = NodeEpisodes(client, control_period=PERIOD, realtime_factor=1.0)
    start = time.monotonic()
    try:
        with pytest.raises(EpisodeFailed) as failure:
            episodes.run(movement, xyz)
    finally:
        set_controller(client, 'answer_delay', 0.0)
        set_and_check(client, 'whip_plant', 'max_consecutive_misses', NO_GUARD)
    message = str(failure.value)
    assert f'{GUARD + 1} consecutive torque commands from impedance_controller' in message
    assert f'max_consecutive_misses = {GUARD}' in message
    # It stops after the run, not at the end of the 2.1 s episode (answers take 2 ms each).
    assert time.monotonic() - start < 1.0, message


def test_the_real_time_setup_is_applied_to_every_thread_of_plant_and_controller(nodes,
                                                                                client):
    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python
    cpus = set()
    for name in ('whip_plant', 'impedance_controller'):
        service = client.create_client(GetParameters, f'/{name}/get_parameters')
        try:
            answer = call(service, GetParameters.Request(
                names=['realtime_priority', 'cpu', 'lock_memory', 'freeze_gc']), 10.0)
        finally:
            client.destroy_client(service)
        priority, cpu, locked, frozen = (parameter_value_to_python(v) for v in answer.values)
        assert cpu >= 0 and locked and frozen
        # The plant at SCHED_FIFO; the controller, which polls all the time, not (the
        # kernel's real-time throttling would stop it 50 ms a second).
        assert (priority > 0) == (name == 'whip_plant')
        pid = nodes.processes[name].pid
        threads = [int(t) for t in os.listdir(f'/proc/{pid}/task')]
        assert len(threads) > 3                       # the middleware's threads among them
        assert all(os.sched_getaffinity(t) == {cpu} for t in threads)
        if priority and fifo_permitted():
            assert all(os.sched_getscheduler(t) == os.SCHED_FIFO for t in threads)
        cpus.add(cpu)
    assert len(cpus) == min(2, len(os.sched_getaffinity(0)))   # each on a CPU of its own


def test_the_controller_drives_the_plant_with_forward_effort_commands(isolated_ros_domain,
                                                                      tmp_path):
    """
    ros2_control's forward effort controller interface: Float64MultiArray, no stamp.

    A forward command answers the newest state; one that comes late must not pass for the
    next state's answer (the loop would run a tick behind from then on: 12 misses moved L*
    by 1.5 m in a trial before the plant took the queued answers first). At a quarter of
    real time, where misses are rare; at 1 kHz it passed 3 of 3 on an idle VM.
    """
    namespace = '/forward'
    with NodeProcesses({'impedance_controller': {'command_output': 'forward'},
                        'whip_plant': {'start_timeout': 2.0,
                                       'max_consecutive_misses': NO_GUARD}},
                       nodes=LOCKSTEP_PAIR, namespace=namespace, log_dir=tmp_path), \
            ros_node('whip_forward_test') as node:
        episodes = NodeEpisodes(node, control_period=PERIOD, realtime_factor=0.25,
                                namespace=namespace)
        held = Movement.from_params([*TABLE1[6][:4], *TABLE1[6][:4], 1.0])
        result = episodes.run(held, target_position(6))
        ticks = -(-result.steps // round(PERIOD / 1e-4))
        assert result.steps == 21001 and not result.unstable
        assert result.deadline_misses < 0.5 * ticks and result.latency_p50_us > 0
        lockstep = EpisodeRunner(control_period=PERIOD).run(held, target_position(6))
        assert abs(result.l_star - lockstep.l_star) < 0.05      # the same posture, held
        with pytest.raises(EpisodeFailed, match='no torque command'):
            NodeEpisodes(node, control_period=PERIOD, namespace=namespace).run(
                held, target_position(6))                      # lockstep needs stamps
