"""Bursts of requests each get an answer; a goal sent after a cancel runs; SIGINT ends nodes."""
import signal
import subprocess
import time

from action_msgs.srv import CancelGoal
from helpers import answered, from_the_executor
import pytest
from rclpy.action import ActionClient
from whip_common.lockstep import wait_until
from whip_common.services import REQUEST_QOS as DEEP
from whip_msgs.action import Optimise as OptimiseAction
from whip_msgs.action import Strike as StrikeAction
from whip_msgs.msg import OptimiseProgress
from whip_msgs.srv import Optimise
from whip_tools.launcher import NodeProcesses
from whip_tools.ros_client import destroy_action_client

pytestmark = pytest.mark.alone     # SIGINT ends every node within two seconds: timed

PERIOD = 1e-3
BURST = 50


def node_parameters(output_dir):
    return {'whip_plant': {'control_period': PERIOD}}


def test_a_burst_of_goals_calls_and_cancels_gets_an_answer_each(nodes, client):
    # A client that sends bursts keeps as many answers as it sends (rclpy's default is 10:
    # under load, answers beyond it are overwritten before the client takes them).
    action = ActionClient(client, OptimiseAction, 'optimise', goal_service_qos_profile=DEEP,
                          result_service_qos_profile=DEEP, cancel_service_qos_profile=DEEP)
    service = client.create_client(Optimise, 'optimise', qos_profile=DEEP)
    try:
        assert action.wait_for_server(30.0) and service.wait_for_service(30.0)
        goal = OptimiseAction.Goal(target=6, max_evaluations=600, control_period=PERIOD)
        started = time.monotonic()
        goals = [from_the_executor(client, lambda: action.send_goal_async(goal))
                 for _ in range(BURST)]
        calls = [from_the_executor(client, lambda: service.call_async(
            Optimise.Request(target=3, max_evaluations=1))) for _ in range(BURST)]
        assert answered(goals, 30.0) == BURST and answered(calls, 30.0) == BURST
        accepted = [f.result() for f in goals if f.result().accepted]
        assert len(accepted) == 1
        assert all(not f.result().success and 'already running' in f.result().message
                   for f in calls)
        running = accepted[0]
        cancels = [from_the_executor(client, running.cancel_goal_async) for _ in range(BURST)]
        assert answered(cancels, 30.0) == BURST
        assert any(f.result().return_code == CancelGoal.Response.ERROR_NONE for f in cancels)
        # A goal right after the cancel waits for the cancelled search, then runs.
        after = from_the_executor(client, lambda: action.send_goal_async(OptimiseAction.Goal(
            target=3, max_evaluations=2, control_period=PERIOD)))
        assert answered([after], 10.0) == 1 and after.result().accepted
        result = from_the_executor(client, after.result().get_result_async)
        assert answered([result], 120.0) == 1
        assert result.result().result.success and result.result().result.evaluations == 2
        burst_s = time.monotonic() - started
    finally:
        destroy_action_client(client, action)
        client.destroy_client(service)
    print(f'burst of {BURST} goals, {BURST} calls and {BURST} cancels answered, and the next '
          f'goal run, in {burst_s:.1f} s')


def sigint_all(nodes, logs, busy):
    """SIGINT every node at once; each must exit 0 within two seconds."""
    asked = time.monotonic()
    for process in nodes.processes.values():
        process.send_signal(signal.SIGINT)
    for name, process in nodes.processes.items():
        code = process.wait(max(2.0 - (time.monotonic() - asked), 0.01))
        assert code == 0, (name, busy, code, (logs / f'{name}.log').read_text()[-2000:])


def test_sigint_ends_every_node_within_two_seconds_idle_or_busy(isolated_ros_domain,
                                                                 tmp_path, monkeypatch):
    from whip_tools.ros_client import ros_node
    # A domain of its own: the module's nodes (the fixture's) run on the module's domain,
    # and a lifecycle manager there would bring them, not these, to active.
    monkeypatch.setenv('ROS_DOMAIN_ID', str((int(isolated_ros_domain) + 40) % 101 + 1))
    for busy in (False, True):
        logs = tmp_path / f'busy-{busy}'
        with NodeProcesses({'whip_plant': {'control_period': PERIOD}}, log_dir=logs) as nodes, \
                ros_node('whip_test_sigint') as client:
            strike = ActionClient(client, StrikeAction, 'strike')   # the last one served
            assert strike.wait_for_server(30.0)
            if not busy:
                sigint_all(nodes, logs, busy)
                continue
            progress = []
            client.create_subscription(OptimiseProgress, 'optimise/progress', progress.append,
                                       10)
            search = subprocess.Popen(['whip', 'optimise', '--target', '6',
                                       '--control-period', str(PERIOD)],
                                      stderr=subprocess.PIPE, text=True)
            try:
                assert wait_until(lambda: len(progress) >= 2, 60.0)   # episodes running
                sigint_all(nodes, logs, busy)
            finally:
                search.kill()
                search.wait(10)
