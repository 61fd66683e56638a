"""The ROS 2 interfaces on the real nodes: the optimise action, lifecycle, live parameters."""
import json
import signal
import subprocess
import threading
import time

from helpers import set_parameter
from lifecycle_msgs.msg import Transition
from lifecycle_msgs.srv import ChangeState
import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from whip_common.lockstep import wait_until
from whip_common.movement import Movement
from whip_common.services import call, lifecycle_state, ServiceFailed
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_common.timing import to_nanoseconds
from whip_msgs.action import Optimise
from whip_optimizer.node_episodes import NodeEpisodes
from whip_tools.ros_client import OptimiseGoal

PERIOD = 1e-3                          # fast episodes (~0.3-1 s each)
ROW3, ROW6 = Movement.from_params(TABLE1[3]), Movement.from_params(TABLE1[6])


def goal(target=6, budget=0, **fields):
    return Optimise.Goal(target=target, max_evaluations=budget, control_period=PERIOD, **fields)


def log_lines(path):
    """Return the evaluation records of a log (its first line holds the settings)."""
    records = [json.loads(line) for line in open(path).read().splitlines()]
    assert 'settings' in records[0]
    return records[1:]


def test_action_feedback_per_evaluation_and_result(client):
    seen = []
    search = OptimiseGoal(client, goal(target=3, budget=3), on_feedback=seen.append)
    result = search.run(timeout_s=120.0)
    search.destroy()
    assert search.status == 'succeeded' and result.success, result.message
    assert result.evaluations == 3 and len(result.params) == 9
    assert wait_until(lambda: len(seen) == 3, 5.0), seen
    assert [e.number for e in seen] == [1, 2, 3]
    assert [e['evaluation'] for e in log_lines(result.log_path)] == [1, 2, 3]


def test_cancel_stops_within_an_episode_keeps_the_log_and_a_new_goal_runs(client):
    seen = []
    search = OptimiseGoal(client, goal(target=6), on_feedback=seen.append)
    outcome = {}
    runner = threading.Thread(target=lambda: outcome.update(result=search.run(600.0)))
    runner.start()
    assert wait_until(lambda: len(seen) >= 3, 60.0), 'no feedback'
    # A second goal while this one runs is refused at once.
    second = OptimiseGoal(client, goal(target=3, budget=1))
    with pytest.raises(ServiceFailed, match='already running'):
        second.run()
    second.destroy()
    asked = time.monotonic()
    result = search.cancel(timeout_s=60.0)
    took = time.monotonic() - asked
    runner.join(timeout=30.0)
    search.destroy()
    assert search.status == 'canceled' and not result.success
    lines = log_lines(result.log_path)
    # Within the episode under way: its end, then the answer (on a loaded machine an
    # episode takes seconds, so the bound is the search's own longest, not a constant).
    longest = max(e['wall_s'] for e in lines)
    assert took < 2 * longest + 1.0, f'cancel took {took:.1f} s, episodes {longest:.1f} s'
    assert [e['evaluation'] for e in lines] == list(range(1, result.evaluations + 1))
    assert result.evaluations >= 3 and 'canceled' in result.message
    best = min(lines, key=lambda e: e['l_star'])
    assert list(result.params) == best['params'] and result.l_star == best['l_star']
    again = OptimiseGoal(client, goal(target=3, budget=2))
    assert again.run(120.0).evaluations == 2 and again.status == 'succeeded'
    again.destroy()


def test_ctrl_c_on_whip_optimise_cancels_the_search_on_the_server(nodes, client, output_dir):
    before = set(output_dir.glob('*.jsonl'))
    # Ctrl-C's SIGINT at its default even if this suite was started with it ignored (a
    # background job of a non-interactive shell is).
    command = subprocess.Popen(['whip', 'optimise', '--target', '6', '--control-period',
                                str(PERIOD)], stderr=subprocess.PIPE, text=True,
                               preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        assert wait_until(lambda: set(output_dir.glob('*.jsonl')) - before, 30.0)
        (log,) = set(output_dir.glob('*.jsonl')) - before
        assert wait_until(lambda: len(log.read_text().splitlines()) >= 3, 60.0)
        command.send_signal(signal.SIGINT)
        _, stderr = command.communicate(timeout=30)
    finally:
        command.kill()
    assert command.returncode == 130, stderr
    assert 'cancelling' in stderr and 'canceled after' in stderr, stderr
    # The command exits once the server has answered the cancel: the search has ended, so
    # the optimiser takes a new goal at once, and the old log no longer grows.
    count = len(log.read_text().splitlines())
    after = OptimiseGoal(client, goal(target=3, budget=1))
    assert after.run(60.0).evaluations == 1
    after.destroy()
    assert len(log.read_text().splitlines()) == count


def change_state(client, name, transition):
    service = client.create_client(ChangeState, f'/{name}/change_state')
    try:
        return call(service, ChangeState.Request(transition=Transition(id=transition)), 10.0)
    finally:
        client.destroy_client(service)


def test_lifecycle_transitions_and_the_optimiser_names_an_inactive_node(client):
    assert lifecycle_state(client, '/whip_plant') == 'active'
    assert lifecycle_state(client, '/impedance_controller') == 'active'
    assert change_state(client, 'impedance_controller',
                        Transition.TRANSITION_DEACTIVATE).success
    try:
        assert lifecycle_state(client, '/impedance_controller') == 'inactive'
        search = OptimiseGoal(client, goal(target=3, budget=1))
        result = search.run(60.0)
        search.destroy()
        assert search.status == 'aborted'
        assert 'impedance_controller is inactive' in result.message, result.message
    finally:
        assert change_state(client, 'impedance_controller',
                            Transition.TRANSITION_ACTIVATE).success
    episodes = NodeEpisodes(client, control_period=PERIOD)
    episodes.check_active()
    assert episodes.run(ROW3, target_position(3)).hit


def test_structural_parameter_applies_at_configure(client):
    refused = set_parameter(client, 'whip_plant', 'scored_nodes', 1)
    assert not refused.successful and 'configure' in refused.reason
    episodes = NodeEpisodes(client, control_period=PERIOD)
    for transition in (Transition.TRANSITION_DEACTIVATE, Transition.TRANSITION_CLEANUP):
        assert change_state(client, 'whip_plant', transition).success
    try:
        assert set_parameter(client, 'whip_plant', 'scored_nodes', 1).successful
        for transition in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE):
            assert change_state(client, 'whip_plant', transition).success
        # Row 3 is hit by a node near the tip, not by the tip alone (the study's finding).
        tip_only = episodes.run(ROW3, target_position(3))
        assert not tip_only.hit and tip_only.closest_node == 25
    finally:
        for transition in (Transition.TRANSITION_DEACTIVATE, Transition.TRANSITION_CLEANUP):
            change_state(client, 'whip_plant', transition)
        set_parameter(client, 'whip_plant', 'scored_nodes', 15)
        for transition in (Transition.TRANSITION_CONFIGURE, Transition.TRANSITION_ACTIVATE):
            change_state(client, 'whip_plant', transition)
    assert episodes.run(ROW3, target_position(3)).hit


@pytest.mark.parametrize('node_name, name, value, reason', [
    ('whip_plant', 'command_timeout', 0.0, 'range'),
    ('whip_plant', 'episode_duration', 1e9, 'range'),
    ('whip_plant', 'control_period', 1.5e-4, 'multiple'),
    ('whip_plant', 'viewing_rate', -1.0, 'range'),
    ('whip_plant', 'scored_nodes', 99, 'range'),
    ('impedance_controller', 'stiffness', [1.0, 2.0], '16 finite'),
    ('whip_optimizer', 'episode_timeout', 0.0, 'range'),
    # Values of the right type that would aim the system at harm (whip_common.limits).
    ('whip_plant', 'realtime_factor', 1e-9, 'realtime_factor must be in'),
    ('whip_plant', 'control_period', 10.0, 'range'),
    ('impedance_controller', 'stiffness', [1e300] + [0.0] * 4 + [1.0] + [0.0] * 4 + [1.0]
     + [0.0] * 4 + [1.0], 'eigenvalue'),
    ('impedance_controller', 'stiffness', [1e6] + [0.0] * 4 + [1.0] + [0.0] * 4 + [1.0]
     + [0.0] * 4 + [1.0], 'eigenvalue'),
    ('impedance_controller', 'stiffness', [-1.0] + [0.0] * 4 + [1.0] + [0.0] * 4 + [1.0]
     + [0.0] * 4 + [1.0], 'positive definite'),
    ('impedance_controller', 'stiffness', [1.0, 2.0] + [0.0] * 3 + [1.0] + [0.0] * 4 + [1.0]
     + [0.0] * 4 + [1.0], 'symmetric'),
    ('whip_optimizer', 'output_dir', '/etc', 'read-only'),
    ('whip_optimizer', 'worker_namespaces', ['bad ns!!'], 'worker namespace'),
])
def test_bad_parameter_values_are_refused_with_a_reason(client, node_name, name, value, reason):
    result = set_parameter(client, node_name, name, value)
    assert not result.successful and reason in result.reason, result.reason


def test_read_only_parameters_are_refused(client, tmp_path):
    from whip_tools.launcher import executable
    recorder = subprocess.Popen([executable('whip_bag', 'recorder'), '--ros-args', '-p',
                                 f'output_dir:={tmp_path}', '-p', 'bag_name:=ro'])
    try:
        assert wait_until(lambda: ('whip_recorder', '/') in
                          client.get_node_names_and_namespaces(), 20.0)
        result = set_parameter(client, 'whip_recorder', 'output_dir', '/elsewhere')
        assert not result.successful and 'read-only' in result.reason.lower(), result.reason
    finally:
        recorder.send_signal(signal.SIGINT)
        recorder.wait(timeout=15)


def test_runtime_parameters_apply_from_the_next_episode(client):
    stamps = set()
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    subscription = client.create_subscription(
        JointState, '/joint_states', lambda m: stamps.add(to_nanoseconds(m.header.stamp)), qos)
    try:
        assert wait_until(lambda: subscription.get_publisher_count() > 0, 10.0)
        default_period = NodeEpisodes(client)            # the plant's control_period
        assert set_parameter(client, 'whip_plant', 'control_period', 2e-3).successful
        assert set_parameter(client, 'whip_plant', 'episode_duration', 0.5).successful
        result = default_period.run(ROW6, target_position(6))
        assert result.steps == 5001                      # 0.5 s at 0.1 ms, a miss
        assert wait_until(lambda: len(stamps) == 251, 5.0), len(stamps)   # 0.5 s / 2 ms + 1
        assert max(stamps) == 500_000_000
    finally:
        client.destroy_subscription(subscription)
        set_parameter(client, 'whip_plant', 'control_period', 1e-4)
        set_parameter(client, 'whip_plant', 'episode_duration', 2.1)


def test_a_plant_changed_mid_search_ends_the_search_instead_of_mixing_its_evaluations(client):
    seen = []
    search = OptimiseGoal(client, goal(target=6, budget=20), on_feedback=seen.append)
    outcome = {}
    runner = threading.Thread(target=lambda: outcome.update(result=search.run(300.0)))
    runner.start()
    try:
        assert wait_until(lambda: len(seen) >= 2, 60.0), 'no feedback'
        assert set_parameter(client, 'whip_plant', 'episode_duration', 2.0).successful
        runner.join(timeout=120.0)
    finally:
        set_parameter(client, 'whip_plant', 'episode_duration', 2.1)
        search.destroy()
    result = outcome['result']
    assert search.status == 'aborted' and not result.success
    assert 'changed during the run (duration 2.1 -> 2.0)' in result.message, result.message
    lines = log_lines(result.log_path)
    assert lines and {json.dumps(e['provenance'], sort_keys=True) for e in lines} == \
        {json.dumps(lines[0]['provenance'], sort_keys=True)}       # one plant in the log
    assert all(e['provenance']['duration'] == 2.1 for e in lines)


def test_a_resume_against_another_plant_refuses(tmp_path):
    from whip_search.episode import EpisodeRunner
    from whip_search.target_search import MixedProvenance, TargetSearch
    from whip_sim.model import WhipParams
    log = tmp_path / 'two-plants.jsonl'
    cut = TargetSearch(target=3, episodes=EpisodeRunner(control_period=PERIOD), budget=5,
                       log_path=log).run(should_stop=lambda: False)
    assert cut.evaluations == 5
    other = EpisodeRunner(control_period=PERIOD, whip=WhipParams(link_length=0.075))
    with pytest.raises(MixedProvenance, match='log was made by another plant .*model_sha256'):
        TargetSearch(target=3, episodes=other, budget=8, log_path=log, resume=True).run()
    assert len(log_lines(log)) == 5                        # nothing of the other plant
