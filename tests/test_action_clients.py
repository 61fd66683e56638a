"""
Action clients made and destroyed while the `whip` command's node spins leave it spinning.

rclpy's ActionClient.destroy, called beside an executor spinning in another thread, ended
that thread within a few clients ("action client pointer is invalid"): a fuzzing test's
every later call then went unanswered. whip_tools.ros_client destroys them in the
executor's thread.
"""
import threading

import pytest
from rclpy.action import ActionClient
from whip_msgs.action import Optimise
from whip_tools.ros_client import destroy_action_client, ros_node

CLIENTS = 200


@pytest.fixture
def thread_errors():
    """Collect the exceptions that end threads during the test."""
    errors, saved = [], threading.excepthook
    threading.excepthook = lambda failure: errors.append(failure.exc_value)
    yield errors
    threading.excepthook = saved


@pytest.mark.timeout(120)
def test_action_clients_destroyed_beside_the_spinning_executor_leave_it_spinning(
        isolated_ros_domain, thread_errors):
    with ros_node('whip_test_action_clients') as node:
        for _ in range(CLIENTS):
            destroy_action_client(node, ActionClient(node, Optimise, 'optimise'))
        ran = threading.Event()
        node.executor.create_task(ran.set)
        assert ran.wait(5.0), 'the executor stopped spinning'
    assert thread_errors == []
