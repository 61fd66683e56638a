"""run_node with real rclpy, in a process of its own: a signal while the node starts or runs."""
import os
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


# A node whose callback takes the KeyboardInterrupt a signal raises, as a pybind11 cast in
# rclpy does (it comes out as a RuntimeError the plant's episode service answers): the node
# must still end, and its stop run.
INTERRUPT_SWALLOWED = """
import os, signal, sys, time
from rclpy.node import Node
from whip_common.node_main import run_node

class Swallowing(Node):
    def __init__(self):
        super().__init__('whip_test_swallowing')
        self.create_timer(0.1, self.tick)

    def tick(self):
        try:
            os.kill(os.getpid(), signal.{signal})
            time.sleep(1.0)
        except KeyboardInterrupt:
            print('swallowed', flush=True)

def stop(node):
    print('stopped', flush=True)

sys.exit(run_node(Swallowing, stop=stop))
"""


@pytest.mark.timeout(60)
@pytest.mark.parametrize('name', ['SIGINT', 'SIGTERM'])
def test_a_signal_a_callback_swallowed_still_ends_the_node(name):
    run = run_script(INTERRUPT_SWALLOWED.format(signal=name))
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ['swallowed', 'stopped'], run.stderr
    assert 'Traceback' not in run.stderr
