"""run_node with real rclpy, in a process of its own: a signal while the node starts or runs."""
import os
import signal
import subprocess
import sys

import pytest

# A node that is signalled from inside its constructor, once it has started its work (as a
# recorder whose thread is already writing): its stop must still run.
SIGNALLED_WHILE_STARTING = """
import os, signal, sys
from rclpy.node import Node
from whip_common.node_main import run_node

class Starting(Node):
    def __init__(self):
        super().__init__('whip_test_starting')
        os.kill(os.getpid(), signal.{signal})
        print('constructed', flush=True)

def stop(node):
    print('stopped', flush=True)

sys.exit(run_node(Starting, stop=stop))
"""


def run_script(script: str) -> subprocess.CompletedProcess:
    """Run `script` in a Python process of its own (a hang fails at 30 s)."""
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    return subprocess.run([sys.executable, '-c', script], capture_output=True, text=True,
                          timeout=30, env=env)


@pytest.mark.timeout(60)
@pytest.mark.parametrize('name', ['SIGINT', 'SIGTERM'])
def test_a_signal_while_the_node_starts_is_held_and_its_stop_runs(name):
    run = run_script(SIGNALLED_WHILE_STARTING.format(signal=name))
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ['constructed', 'stopped'], run.stderr
    assert 'Traceback' not in run.stderr


# A node whose callback runs long (as the plant's episode does) and is signalled in it: the
# signal is not raised in the callback (raised, it came out of rclpy's C++ as a RuntimeError
# or a SystemError), the callback sees `signalled()` and ends, the node ends with status 0,
# and its stop runs whole though a second signal comes while it runs.
SIGNALLED_IN_A_LONG_CALLBACK = """
import os, signal, sys, time
from rclpy.node import Node
from whip_common.node_main import run_node
from whip_common.signals import signalled

class Long(Node):
    def __init__(self):
        super().__init__('whip_test_long')
        self.create_timer(0.1, self.tick)

    def tick(self):
        os.kill(os.getpid(), signal.{signal})
        ends = time.monotonic() + 10.0
        while not signalled() and time.monotonic() < ends:
            time.sleep(0.01)
        print('noticed' if signalled() else 'unnoticed', flush=True)

def stop(node):
    os.kill(os.getpid(), signal.{signal})
    time.sleep(0.2)
    print('stopped', flush=True)

sys.exit(run_node(Long, stop=stop))
"""


@pytest.mark.timeout(60)
@pytest.mark.parametrize('name', ['SIGINT', 'SIGTERM'])
def test_a_signal_in_a_long_callback_is_noticed_not_raised_and_the_stop_runs_whole(name):
    run = run_script(SIGNALLED_IN_A_LONG_CALLBACK.format(signal=name))
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ['noticed', 'stopped'], run.stderr
    assert 'Traceback' not in run.stderr


# A node's main that crashes in C, as rclpy did now and then when a service was destroyed
# after the context: its process must not die silent.
CRASHES_IN_C = """
import ctypes, sys, types
sys.modules['crashing_node'] = types.SimpleNamespace(main=lambda: ctypes.string_at(0))
from whip_common.signals import run_main
sys.exit(run_main('crashing_node'))
"""


@pytest.mark.timeout(60)
def test_a_node_that_crashes_in_c_leaves_its_python_traceback():
    run = run_script(CRASHES_IN_C)
    assert run.returncode == -signal.SIGSEGV, (run.returncode, run.stderr)
    assert 'Fatal Python error: Segmentation fault' in run.stderr, run.stderr
    assert 'in <lambda>' in run.stderr and 'run_main' in run.stderr, run.stderr
