"""
SIGINT under load stops every node cleanly: exit 0, no traceback, five times in a row.

Each node's main is whip_common.node_main.run_node: rclpy without its signal handler, the
node destroyed before the context shuts down. A busy CPU beside the nodes (a stand-in for
.ci/run's image build) once made the plant exit -11 when rclpy's handler had shut the
context down under it.
"""
import multiprocessing
import os
import signal
import subprocess

import pytest
from whip_common.lockstep import wait_until
from whip_msgs.msg import OptimiseProgress
from whip_tools.launcher import NodeProcesses
from whip_tools.ros_client import ros_node

PERIOD = 1e-3
ROUNDS = 5


def burn(stop):
    os.nice(19)           # it takes what the tests beside leave: `make test` runs two workers
    while not stop.is_set():
        pass


@pytest.fixture
def busy_cpu():
    """Keep a CPU busy with a spinning process for the test's length, at the lowest priority."""
    stop = multiprocessing.Event()
    burner = multiprocessing.Process(target=burn, args=(stop,), daemon=True)
    burner.start()
    yield
    stop.set()
    burner.join(10)
    if burner.is_alive():
        burner.kill()


@pytest.mark.timeout(600)
def test_sigint_mid_search_under_load_ends_every_node_with_status_0(isolated_ros_domain,
                                                                     tmp_path, busy_cpu):
    for round_ in range(ROUNDS):
        logs = tmp_path / f'round-{round_}'
        with NodeProcesses({'whip_plant': {'control_period': PERIOD}}, log_dir=logs) as nodes, \
                ros_node('whip_test_stop') as client:
            progress = []
            client.create_subscription(OptimiseProgress, 'optimise/progress', progress.append,
                                       10)
            search = subprocess.Popen(['whip', 'optimise', '--target', '6', '--control-period',
                                       str(PERIOD)], stderr=subprocess.DEVNULL)
            try:
                assert wait_until(lambda: len(progress) >= 2, 60.0), 'no search running'
                for process in nodes.processes.values():
                    process.send_signal(signal.SIGINT)
                for name, process in nodes.processes.items():
                    code = process.wait(20)
                    said = (logs / f'{name}.log').read_text()
                    assert code == 0 and 'Traceback' not in said, (round_, name, code,
                                                                   said[-2000:])
            finally:
                search.kill()
                search.wait(10)
