"""Start the plant, controller and optimiser nodes as separate processes, and stop them.

The pip-based stand-in for `ros2 launch whip_optimizer whip.launch.py`: it runs the same
executables `ros2 run` would (install/<pkg>/lib/<pkg>/<exe>) with each node's YAML.
"""
import os
import signal
import subprocess
import time
from pathlib import Path

from ament_index_python.packages import get_package_prefix, get_package_share_directory

# (package, executable, node name)
NODES = (
    ('whip_sim', 'plant_node', 'whip_plant'),
    ('whip_controller', 'impedance_controller', 'impedance_controller'),
    ('whip_optimizer', 'optimiser_node', 'whip_optimizer'),
)

LOCKSTEP_NODES = ('whip_plant', 'impedance_controller')


def executable(package: str, name: str) -> str:
    """What `ros2 run package name` runs."""
    return str(Path(get_package_prefix(package)) / 'lib' / package / name)


def node_command(package: str, name: str, node: str, parameters: dict = None,
                 namespace: str = '') -> list:
    command = [executable(package, name), '--ros-args', '--params-file',
               str(Path(get_package_share_directory(package)) / 'config' / f'{node}.yaml')]
    if namespace:
        command += ['-r', f'__ns:={namespace}']
    for name, value in (parameters or {}).items():
        command += ['-p', f'{name}:={value}']
    return command


class NodeProcesses:
    """The system's nodes, one process each; a context manager that always stops them."""

    def __init__(self, parameters: dict = None, log_dir=None, nodes=NODES,
                 lockstep_cpu: int = None, namespace: str = ''):
        """`lockstep_cpu`: run plant and controller on this one CPU. They alternate
        strictly, so one CPU is enough, and a wake-up on the same CPU is cheaper than across
        CPUs (measured: ~185 us instead of ~240 us a round trip on a 2-vCPU VM)."""
        self.parameters = parameters or {}
        self.lockstep_cpu = lockstep_cpu
        self.namespace = namespace
        self.log_dir = Path(log_dir) if log_dir else None
        self.nodes = nodes
        self.processes = {}

    def start(self) -> 'NodeProcesses':
        for _, _, node in self.nodes:
            self.start_node(node)
        return self

    def start_node(self, node: str) -> subprocess.Popen:
        """Start (or restart) one node's process."""
        package, name, _ = next(entry for entry in self.nodes if entry[2] == node)
        output = None
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            prefix = self.namespace.strip('/').replace('/', '-')
            output = open(self.log_dir / f'{prefix + "-" if prefix else ""}{node}.log', 'a')
        pin = None
        if self.lockstep_cpu is not None and node in LOCKSTEP_NODES:
            pin = lambda: os.sched_setaffinity(0, {self.lockstep_cpu})  # noqa: E731
        self.processes[node] = subprocess.Popen(
            node_command(package, name, node, self.parameters.get(node), self.namespace),
            stdout=output, stderr=subprocess.STDOUT if output else None,
            env=os.environ.copy(), start_new_session=True, preexec_fn=pin)
        return self.processes[node]

    def stop(self, timeout_s: float = 5.0) -> None:
        """SIGINT (a node's normal Ctrl-C stop), then SIGKILL whatever did not stop."""
        for process in self.processes.values():
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
        deadline = time.monotonic() + timeout_s
        for process in self.processes.values():
            try:
                process.wait(max(deadline - time.monotonic(), 0.1))
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()

    def dead(self) -> list:
        return [name for name, p in self.processes.items() if p.poll() is not None]

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
