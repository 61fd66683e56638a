"""run_node with real rclpy, in a process of its own: a signal while the node starts."""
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


@pytest.mark.timeout(60)
@pytest.mark.parametrize('name', ['SIGINT', 'SIGTERM'])
def test_a_signal_while_the_node_starts_is_held_and_its_stop_runs(name):
    env = {**os.environ, 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    run = subprocess.run([sys.executable, '-c', SIGNALLED_WHILE_STARTING.format(signal=name)],
                         capture_output=True, text=True, timeout=30, env=env)
    assert run.returncode == 0, run.stderr
    assert run.stdout.split() == ['constructed', 'stopped'], run.stderr
    assert 'Traceback' not in run.stderr
