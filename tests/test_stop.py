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


# (package, executable) of every node: a signal while it still imports rclpy and its own
# modules (most of a second) ends it with status 0 and no traceback.
EXECUTABLES = [('whip_sim', 'plant_node'), ('whip_controller', 'impedance_controller'),
               ('whip_optimizer', 'optimiser_node'), ('whip_mocap', 'mocap_node'),
               ('whip_bag', 'recorder')]
SIGTERM_BIT = 1 << (signal.SIGTERM - 1)


def _catches_sigterm(pid: int) -> bool:
    """Whether the process has a handler for SIGTERM (/proc's SigCgt mask)."""
    with open(f'/proc/{pid}/status') as status:
        caught = next(line for line in status if line.startswith('SigCgt:'))
    return bool(int(caught.split()[1], 16) & SIGTERM_BIT)


def _has_loaded(pid: int, library: str) -> bool:
    with open(f'/proc/{pid}/maps') as maps:
        return library in maps.read()


@pytest.mark.timeout(120)
@pytest.mark.parametrize('package,name', EXECUTABLES)
@pytest.mark.parametrize('number', [signal.SIGINT, signal.SIGTERM])
def test_a_signal_while_a_node_imports_ends_it_with_status_0_and_no_traceback(
        isolated_ros_domain, package, name, number):
    from whip_tools.launcher import executable
    process = subprocess.Popen([executable(package, name)], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    try:
        assert wait_until(lambda: _catches_sigterm(process.pid), 20.0, poll_s=0.001), \
            'no SIGTERM handler'
        # Recorded before rclpy is loaded: before the executable imports its node's module.
        assert not _has_loaded(process.pid, '_rclpy_pybind11')
        process.send_signal(number)
        code = process.wait(20)
        said = process.stderr.read()
        assert code == 0 and 'Traceback' not in said, (code, said[-2000:])
    finally:
        process.kill()
        process.wait(10)
