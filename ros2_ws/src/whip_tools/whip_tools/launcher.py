"""
Start the plant, controller and optimiser nodes as separate processes, and stop them.

The pip-based stand-in for `ros2 launch whip_bringup whip.launch.py`: it reads the same
system table (whip_bringup/config/system.yaml) and runs the executables `ros2 run` would
(install/<pkg>/lib/<pkg>/<exe>) with each node's YAML.
"""
from dataclasses import dataclass
import fcntl
import os
from pathlib import Path
import signal
import subprocess
import tempfile
import time

from ament_index_python.packages import get_package_prefix, get_package_share_directory
from whip_common.node_main import SHUT_DOWN_STATUS
from whip_common.processes import die_with_parent
from whip_common.realtime import set_scheduling
from whip_common.services import ServiceFailed
import yaml


@dataclass(frozen=True)
class SystemNode:
    """One entry of the system table."""

    name: str
    package: str
    executable: str
    parameters: str          # file name in whip_bringup/config
    lockstep: bool           # the plant/controller pair that alternates tick by tick
    managed: bool            # a lifecycle node: configured and activated after its start
    optional: bool = False   # started only when asked for (the motion capture stand-in)
    nice: int = 0            # its niceness: a sensor's driver yields to the control loop


def bringup_config() -> Path:
    """Return the installed config directory of whip_bringup."""
    return Path(get_package_share_directory('whip_bringup')) / 'config'


def system_table() -> dict:
    """whip_bringup's system.yaml: the nodes (what the launch file starts) and respawn."""
    return yaml.safe_load((bringup_config() / 'system.yaml').read_text())


def system_nodes() -> tuple:
    """Return every node of the system table, the optional ones too."""
    return tuple(SystemNode(**entry) for entry in system_table()['nodes'])


# s to look in the graph for the system's nodes started by something else than `whip up`
# (a launch file, another host) before starting new ones; another `whip up` on this
# machine and domain is found at once by its lock.
DISCOVERY_WAIT = 1.5
ANSWER_WITHIN = 2.0        # s a node found there has to answer, or it is a dead one

ALL_NODES = system_nodes()
NODES = tuple(node for node in ALL_NODES if not node.optional)     # the system by default
MOCAP = next(node for node in ALL_NODES if node.name == 'whip_mocap')
LOCKSTEP_PAIR = tuple(node for node in NODES if node.lockstep)


def running_duplicates(namespace: str = '', nodes=NODES, wait_s: float = DISCOVERY_WAIT):
    """
    Names of the system's nodes that already run on this ROS domain (in `namespace`).

    A node in the graph counts only if it answers its parameter service: a killed node
    stays in the graph until its participant's lease ends (20 s), and a node restarted in
    that time (a container's restart policy) must not be refused.
    """
    from whip_common.lockstep import wait_until
    from whip_common.services import ask_parameters, resolve, ServiceFailed

    from .ros_client import ros_node
    wanted = {(n.name, namespace or '/') for n in nodes}
    found = set()
    with ros_node('whip_up_check') as client:

        def look():
            found.update(wanted & set(client.get_node_names_and_namespaces()))
            return found == wanted

        def answers(name):
            try:
                ask_parameters(client, resolve(name, namespace), ANSWER_WITHIN)
                return True
            except ServiceFailed:
                return False

        wait_until(look, wait_s, poll_s=0.1)
        return sorted(name for name, _ in found if answers(name))


def refuse_duplicates(namespace: str = '', nodes=NODES):
    """
    Raise RuntimeError naming what runs if the system's nodes run on this ROS domain.

    Takes the machine's lock of the domain first (held until the returned lock is closed
    or the process ends): a second `whip up` here is refused at once; then looks in the
    graph for DISCOVERY_WAIT, for nodes started by other means or on other hosts.
    """
    domain = os.environ.get('ROS_DOMAIN_ID', '0')
    suffix = namespace.replace('/', '-') + ('' if nodes == NODES else
                                            '-' + '-'.join(n.name for n in nodes))
    lock = open(Path(tempfile.gettempdir()) / f'whip-up-domain-{domain}{suffix}.lock', 'a+')
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.seek(0)
        holder = lock.read().strip() or 'another process'
        lock.close()
        raise RuntimeError(f'{", ".join(n.name for n in nodes)} already running on '
                           f'ROS_DOMAIN_ID {domain} (`whip up`, {holder}): stop it (Ctrl-C), '
                           'or use another ROS_DOMAIN_ID') from None
    lock.truncate(0)
    lock.write(f'pid {os.getpid()}')
    lock.flush()
    duplicates = running_duplicates(namespace, nodes)
    if duplicates:
        lock.close()
        raise RuntimeError(
            f'{", ".join(duplicates)} already running on ROS_DOMAIN_ID {domain}: stop them '
            '(Ctrl-C where they were started), or use another ROS_DOMAIN_ID')
    return lock


def node_parameters(control_period: float = None, realtime: float = None,
                    command_delay: int = None, whip=None, respawn: bool = False,
                    mocap: bool = False) -> dict:
    """
    Parameter overrides per node for the options of `whip up` and `whip demo`.

    `mocap` (the motion capture stand-in is up) has the plant publish whip_state at the
    rate the stand-in samples (FEED_RATE of plant time), only at the instants its camera
    takes at its default rate (the plant's camera_rate): a quarter of the messages at
    240 Hz, which the real-time loop beside the stand-in needs.

    `realtime` (a factor) also turns on the real-time setup of plant and controller, each
    on a CPU of its own where there are two, and keeps the stand-in off the plant's CPU;
    `respawn` makes the optimiser wait for a restarted plant or controller
    (RESTART_TIMEOUT) instead of ending its search.
    """
    plant, controller, optimiser, capture = {}, {}, {}, {}
    if respawn:
        optimiser['restart_timeout'] = system_table()['respawn']['restart_timeout']
    if control_period:
        plant['control_period'] = control_period
    if mocap:
        from whip_mocap.capture import DEFAULT_RATE, FEED_RATE
        plant.update(viewing_rate=FEED_RATE, camera_rate=DEFAULT_RATE)
    if command_delay is not None:
        plant['command_delay_ticks'] = command_delay
    if whip is not None:
        from whip_sim.model import WHIP_FIELDS
        plant.update({f'whip_{name}': getattr(whip, name) for name in WHIP_FIELDS})
    if realtime:
        plant['realtime_factor'] = realtime
        cpus = sorted(os.sched_getaffinity(0))
        # Each on a CPU of its own, polling for the other's message instead of sleeping on
        # it. The plant runs SCHED_FIFO (it sleeps between ticks); the controller, which
        # polls all the time, runs SCHED_OTHER: at SCHED_FIFO the kernel's real-time
        # throttling (sched_rt_runtime_us, 95%) would stop it for 50 ms every second.
        plant.update(realtime_priority=REALTIME_PRIORITY, cpu=cpus[-1], lock_memory=True,
                     freeze_gc=True, poll_window=REALTIME_PERIOD_POLL,
                     realtime_spin=REALTIME_SPIN)
        controller.update(realtime_priority=0, cpu=cpus[0], lock_memory=True, freeze_gc=True,
                          poll_window=CONTROLLER_POLL)
        if mocap:       # off the plant's CPU: beside the controller where there are two
            capture['cpu'] = cpus[max(len(cpus) - 2, 0)]
    return {name: values for name, values in
            (('whip_plant', plant), ('impedance_controller', controller),
             ('whip_optimizer', optimiser), ('whip_mocap', capture)) if values}


REALTIME_PRIORITY = 50        # SCHED_FIFO priority, ros2_control's default
REALTIME_PERIOD_POLL = 0.0003  # s the plant polls for an answer, then sleeps on it
CONTROLLER_POLL = 0.01        # s the controller polls for the next state (all the time)
REALTIME_SPIN = 0.0001        # s the plant spins (not sleeps) before a tick is due
SUPERVISE_EVERY = 0.05        # s between looks at the node processes


def supervise(nodes: 'NodeProcesses', respawn: bool = False, report=print) -> int:
    """
    Watch the node processes until SIGTERM or Ctrl-C (0); a death is reported at once.

    With `respawn` a node that died is started again and, if managed, brought back to
    active, as launch_ros's respawn does; without, the others go on (as in a launch file)
    and the supervision ends (1) when none is left.
    """
    signal.signal(signal.SIGTERM, _stop_on_signal)
    reported = set()
    try:
        while True:
            for name in set(nodes.dead()) - reported:
                report(f'{name} stopped unexpectedly ({nodes.exit_reason(name)})')
                if not respawn:
                    reported.add(name)
                    continue
                nodes.start_node(name)
                try:
                    nodes.activate([name])
                except ServiceFailed as error:
                    report(f'{name} restarted but not active: {error}')
                    continue
                report(f'{name} restarted (pid {nodes.processes[name].pid}) and active')
            if len(reported) == len(nodes.processes):
                return 1
            time.sleep(SUPERVISE_EVERY)
    except (KeyboardInterrupt, SystemExit):
        return 0


def _stop_on_signal(signum, frame):
    raise SystemExit(0)


def executable(package: str, name: str) -> str:
    """Return what `ros2 run package name` runs."""
    return str(Path(get_package_prefix(package)) / 'lib' / package / name)


def node_command(node: SystemNode, parameters: dict = None, namespace: str = '',
                 params_files=()) -> list:
    """
    Return the command line of one node: its YAML, namespace and parameter overrides.

    `params_files` (ROS 2 parameter files, several nodes in one) come after the node's
    YAML, and `parameters` (name -> value, or YAML text) after them: the later wins.
    """
    command = [executable(node.package, node.executable), '--ros-args',
               '--params-file', str(bringup_config() / node.parameters)]
    for path in params_files:
        command += ['--params-file', str(path)]
    if namespace:
        command += ['-r', f'__ns:={namespace}']
    for name, value in (parameters or {}).items():
        command += ['-p', f'{name}:={value}']
    return command


class NodeProcesses:
    """The system's nodes, one process each; a context manager that always stops them."""

    def __init__(self, parameters: dict = None, log_dir=None, nodes=NODES,
                 lockstep_cpu: int = None, namespace: str = '', params_files=()):
        """
        Nodes of the system table, not yet started.

        `lockstep_cpu`: run plant and controller on this one CPU. They alternate strictly,
        so one CPU is enough, and a wake-up on the same CPU is cheaper than across CPUs
        (measured: ~185 us instead of ~240 us a round trip on a 2-vCPU VM).
        """
        self.parameters = parameters or {}
        self.lockstep_cpu = lockstep_cpu
        self.namespace = namespace
        self.log_dir = Path(log_dir) if log_dir else None
        self.nodes, self.params_files = nodes, tuple(params_files)
        self.processes = {}

    def start(self) -> 'NodeProcesses':
        """Start every node and bring the managed ones to active; returns self."""
        for node in self.nodes:
            self.start_node(node.name)
        try:
            self.activate()
        except Exception:
            self.stop()
            raise
        return self

    def activate(self, names=None, timeout_s: float = 30.0) -> None:
        """Configure and activate the managed nodes (of `names`), as a lifecycle manager."""
        from whip_common.services import bring_to_active, resolve

        from .ros_client import ros_node
        managed = [n.name for n in self.nodes if n.managed and (names is None or n.name in names)]
        if not managed:
            return
        with ros_node('whip_lifecycle_manager') as client:
            for name in managed:
                try:
                    bring_to_active(client, resolve(name, self.namespace), timeout_s)
                except ServiceFailed:
                    if name in self.dead():
                        raise RuntimeError(f'{name} did not start ({self.exit_reason(name)}): '
                                           'its reason is in its output above') from None
                    raise

    def start_node(self, name: str) -> subprocess.Popen:
        """Start (or restart) one node's process."""
        node = next(entry for entry in self.nodes if entry.name == name)
        output = None
        if self.log_dir:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            prefix = self.namespace.strip('/').replace('/', '-')
            output = open(self.log_dir / f'{prefix + "-" if prefix else ""}{name}.log', 'a')
        overrides = self.parameters.get(name, {})
        cpu = overrides.get('cpu', self.lockstep_cpu if node.lockstep else None)
        priority = overrides.get('realtime_priority', 0)

        def prepare_child():
            die_with_parent()           # even when the launcher is SIGKILLed
            # A node's stop is its Ctrl-C: never an ignored SIGINT inherited from a script.
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            # Before exec, so that every thread of the node (DDS's too) inherits them.
            set_scheduling(priority, -1 if cpu is None else cpu, all_threads=False)
            if node.nice:
                os.nice(node.nice)
        self.processes[name] = subprocess.Popen(
            node_command(node, self.parameters.get(name), self.namespace, self.params_files),
            stdout=output, stderr=subprocess.STDOUT if output else None,
            env=os.environ.copy(), start_new_session=True, preexec_fn=prepare_child)
        return self.processes[name]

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
        """Names of the nodes whose process has ended."""
        return [name for name, p in self.processes.items() if p.poll() is not None]

    def exit_reason(self, name: str) -> str:
        """How a node's process ended: its exit status or the signal that killed it."""
        code = self.processes[name].poll()
        if code is None:
            return 'running'
        if code < 0:
            return f'killed by {signal.Signals(-code).name}'
        if code == SHUT_DOWN_STATUS:
            return f'shut down by a lifecycle transition, exit status {code}'
        return f'exit status {code}'

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
