"""
The floors of the loops: what bare rclpy achieves with the system's messages, no physics.

Two processes, as plant and controller are: `python -m whip_tools.floor controller` answers
each sensor_msgs/JointState on `joint_states` with a whip_msgs/TorqueCommand carrying its
stamp (no control law); `python -m whip_tools.floor plant` runs the plant's own real-time
command source (whip_sim.command_sources.RealtimeCommands, the same deadline and miss
accounting) over a bare transport, burning the plant's measured physics time as CPU each
tick instead of simulating, and prints one JSON line with what it measured. `whip bench
realtime` runs it beside the system in the same sitting. With `--lockstep` the plant runs
the plant's lockstep command source instead (whip_sim.command_sources.LockstepCommands:
each tick's state published, its command awaited, with the same QoS, take loop and wait
strategy), burning the system's physics time a tick instead of simulating: the bare round
trip that `whip bench nodes` prints beside the system's messaging per tick.

The floor's nodes live in a namespace of their own (FLOOR_NAMESPACE): `whip bench nodes` runs
it while the system's plant and controller are up, and a controller that heard the floor's
joint states would answer them too.
"""
import argparse
import json
import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException
from sensor_msgs.msg import JointState
from whip_common.lockstep import DirectSubscription, LOCKSTEP_QOS, set_stamp, wait_until
from whip_common.realtime import FrozenCollector, lock_memory, set_scheduling
from whip_common.study import EPISODE_DURATION, JOINT_NAMES, N_JOINTS
from whip_common.system_key import command_tag, system_key
from whip_common.timing import TickSchedule, to_nanoseconds
from whip_msgs.msg import TorqueCommand
from whip_sim.command_sources import Command, LockstepCommands, RealtimeCommands

MOVEMENT_ID = 1
FLOOR_NAMESPACE = 'whip_floor'


class BareTransport:
    """Joint states out, torque commands in: nothing else (no view, no clock)."""

    def __init__(self, node):
        """Return the two topics of `node`."""
        self._state = JointState(name=list(JOINT_NAMES))
        self._publisher = node.create_publisher(JointState, 'joint_states', LOCKSTEP_QOS)
        self.commands = DirectSubscription(node, TorqueCommand, 'torque_command')
        self.key = system_key()          # the plant's checks, the tag's among them

    def publish_state(self, stamp_ns, q, dq, effort):
        """Publish a tick's joint state."""
        set_stamp(self._state.header.stamp, stamp_ns)
        self._state.position, self._state.velocity, self._state.effort = q, dq, effort
        self._publisher.publish(self._state)

    def take(self, timeout_s, poll_s=0.0):
        """Take the next command, or None after `timeout_s`."""
        message = self.commands.take(timeout_s, poll_s)
        if message is None:
            return None
        return Command(to_nanoseconds(message.header.stamp), message.movement_id, message.effort,
                       message.tag)

    def idle(self, until):
        """Nothing to do between ticks."""

    def check_writers(self, tick):
        """Nothing to check: the floor has one writer per topic."""


def burn(seconds: float) -> None:
    """Keep the CPU busy for `seconds`, as the physics of a tick does."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def run_plant(node, args) -> dict:
    """Return the floor's episode: real-time ticks, burning `args.burn_us` of CPU per tick."""
    transport = BareTransport(node)
    wait_until(lambda: transport.commands.subscription.get_publisher_count() > 0, 10.0)
    schedule = TickSchedule.for_episode(args.duration, args.period, 1e-4)
    source = RealtimeCommands(transport, schedule, MOVEMENT_ID, period_wall=args.period,
                              start_timeout=10.0, command_timeout=1.0, delay_ticks=args.delay,
                              max_consecutive_misses=10**9, spin_s=args.spin,
                              poll_s=args.poll)
    q, dq = [0.0] * N_JOINTS, [0.0] * N_JOINTS
    physics = args.burn_us * 1e-6
    for tick in range(schedule.count):
        source(tick, q, dq)
        burn(physics)
    stats = source.stats
    wall = time.perf_counter() - source.start
    return {'ticks': schedule.count, 'misses': stats.misses,
            'longest_miss_run': stats.longest_run,
            'latency_p50_us': stats.percentile_us(0.5),
            'latency_p99_us': stats.percentile_us(0.99),
            'latency_p999_us': stats.percentile_us(0.999),
            'latency_max_us': stats.percentile_us(1.0),
            'real_time_factor': (schedule.count - 1) * args.period / wall}


def run_lockstep_plant(node, args) -> dict:
    """Return the lockstep floor's episode: per tick, a state out and its command back."""
    transport = BareTransport(node)
    wait_until(lambda: transport.commands.subscription.get_publisher_count() > 0, 10.0)
    schedule = TickSchedule.for_episode(args.duration, args.period, 1e-4)
    source = LockstepCommands(transport, schedule, MOVEMENT_ID, start_timeout=10.0,
                              command_timeout=1.0, poll_s=args.poll, delay_ticks=args.delay)
    q, dq = [0.0] * N_JOINTS, [0.0] * N_JOINTS
    physics = args.burn_us * 1e-6
    source(0, q, dq)                   # the first answer waits for discovery: not timed
    start = time.perf_counter()
    for tick in range(1, schedule.count):
        burn(physics)                  # the tick's physics, as the plant's: the peer idles
        source(tick, q, dq)
    wall = time.perf_counter() - start
    ticks = schedule.count - 1
    return {'ticks': ticks, 'wall_s': wall,
            'per_tick_us': (wall - physics * ticks) / max(ticks, 1) * 1e6}


def run_controller(node, stop, poll_s: float = 0.0) -> None:
    """Answer every joint state at once with a torque command of its stamp, tagged."""
    key = system_key()
    states = DirectSubscription(node, JointState, 'joint_states')
    publisher = node.create_publisher(TorqueCommand, 'torque_command', LOCKSTEP_QOS)
    command = TorqueCommand(name=list(JOINT_NAMES), movement_id=MOVEMENT_ID,
                            effort=[0.0] * N_JOINTS)
    while not stop():
        state = states.take(0.1, poll_s)
        if state is not None:
            command.header.stamp = state.header.stamp
            command.tag = command_tag(key, to_nanoseconds(state.header.stamp), MOVEMENT_ID,
                                      command.effort)
            publisher.publish(command)


def run_floor(controller_args, plant_args) -> dict:
    """Run the floor's controller and plant as two processes; return the plant's JSON line."""
    import signal
    import subprocess
    command = [sys.executable, '-m', 'whip_tools.floor']
    controller = subprocess.Popen(command + ['controller', *controller_args])
    try:
        run = subprocess.run(command + ['plant', *plant_args], capture_output=True, text=True,
                             timeout=120)
        if run.returncode != 0:
            raise RuntimeError(f'the floor plant failed: {run.stderr.strip()[-300:]}')
        return json.loads(run.stdout.strip().splitlines()[-1])
    finally:
        controller.send_signal(signal.SIGINT)   # SIGTERM ends rclpy's threads uncleanly
        controller.wait(timeout=10)


def lockstep_floor(period: float, cpu=None, burn_us: float = 0.0,
                   duration: float = EPISODE_DURATION) -> dict:
    """
    Return the lockstep floor's episode of `duration` s at `period`, on `cpu` if given.

    The plant burns `burn_us` of CPU a tick (the system's physics) before each state, so
    that its peer waits as the system's controller does; `per_tick_us` is the rest.
    """
    common = ['--period', str(period)] + ([] if cpu is None else ['--cpu', str(cpu)])
    return run_floor(common, ['--lockstep', '--burn-us', f'{burn_us:.1f}',
                              '--duration', str(duration), *common])


def main(argv=None) -> int:
    """`plant` or `controller`, with the real-time setup asked for."""
    parser = argparse.ArgumentParser(prog='python -m whip_tools.floor')
    parser.add_argument('role', choices=['plant', 'controller'])
    parser.add_argument('--period', type=float, default=1e-3)
    parser.add_argument('--duration', type=float, default=EPISODE_DURATION)
    parser.add_argument('--burn-us', type=float, default=300.0)
    parser.add_argument('--delay', type=int, default=0)
    parser.add_argument('--spin', type=float, default=2e-4)
    parser.add_argument('--poll', type=float, default=0.0,
                        help='s to poll for a message before sleeping on it (both sides)')
    parser.add_argument('--priority', type=int, default=0)
    parser.add_argument('--cpu', type=int, default=-1)
    parser.add_argument('--lockstep', action='store_true',
                        help='plant: the lockstep command source (with --burn-us)')
    args = parser.parse_args(argv)
    # Before the middleware's threads exist, so that they inherit it.
    set_scheduling(args.priority, args.cpu, all_threads=False)
    if args.priority or args.cpu >= 0:
        lock_memory()
    rclpy.init()
    node = rclpy.create_node(f'whip_floor_{args.role}', namespace=FLOOR_NAMESPACE)
    collector = FrozenCollector()
    collector.freeze()
    collector.pause()
    try:
        if args.role == 'plant':
            run = run_lockstep_plant if args.lockstep else run_plant
            print(json.dumps(run(node, args)), flush=True)
        else:
            run_controller(node, lambda: not rclpy.ok(), args.poll)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
