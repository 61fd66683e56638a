"""whip_plant: the MuJoCo arm and whip as a ROS 2 node, run in lockstep with a controller.

Per control period it publishes the arm's sensor_msgs/JointState on `joint_states`
(stamped with simulation time; /clock, always absolute, follows), waits
for the whip_msgs/TorqueCommand on `torque_command` that carries the same stamp, and
applies that torque for the period (the tick loop of whip_common, as in-process). It
never runs ahead of the controller and never waits on the wall clock, so a run is
deterministic and as fast as the machine allows. Episodes are run by the `~/run_episode`
service; the whip's node positions go out on `whip_state`, and arm, whip and target as a
visualization_msgs/MarkerArray on `whip_markers`, at a viewing rate.

A managed (lifecycle) node: it serves episodes once configured and activated. Parameters
are checked when set (ranges, and the control period against the physics step) and apply
from the next episode; scored_nodes applies at the next configure.
"""
import math
import time

import rclpy
from geometry_msgs.msg import Point
from rclpy.executors import ExternalShutdownException
from rclpy.lifecycle import TransitionCallbackReturn
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray
from whip_common import study
from whip_common.lockstep import LOCKSTEP_QOS, DirectSubscription, set_stamp, to_stamp
from whip_common.managed import ServingNode
from whip_common.movement_message import from_message
from whip_common.parameters import accept, declare, refuse, values
from whip_common.tick_loop import run_ticks
from whip_common.timing import DeadlineStats, TickSchedule, period_steps, to_nanoseconds
from whip_msgs.msg import TorqueCommand, WhipState
from whip_msgs.srv import RunEpisode

from .plant import WhipPlant

RESEND_AFTER = 0.1   # s of wall time
MAX_EPISODE_DURATION = 10.0   # s of simulation: ~80 MB of sensor samples at 0.1 ms
# Read at the start of every episode: a change applies from the next one.
LIVE_PARAMETERS = ('control_period', 'episode_duration', 'command_timeout', 'start_timeout',
                   'viewing_rate', 'clock_rate', 'frame_id', 'poll_window', 'realtime_factor')
MAX_REALTIME_FACTOR = 100.0
# Build the plant: a change is refused while active and applies at the next configure.
STRUCTURAL_PARAMETERS = ('scored_nodes',)


class EpisodeFailed(Exception):
    """An episode could not be run to its end (no controller, a malformed command)."""


class PlantNode(ServingNode):
    """The plant as a managed node: lockstep episodes served by `~/run_episode`.

    configure builds the plant from the parameters and creates its topics and service;
    activate starts serving episodes; deactivate stops (after the running episode);
    cleanup releases the plant.
    """

    def __init__(self, **node_options):
        """Declare the parameters (config/whip_plant.yaml in whip_bringup)."""
        super().__init__('whip_plant', **node_options)
        declare(self, 'control_period', study.CONTROL_PERIOD, 'controller period (s), a '
                'multiple of the 0.1 ms physics step; torque is held between commands',
                value_range=(study.TIMESTEP, 0.1))
        declare(self, 'episode_duration', study.EPISODE_DURATION, 'default episode length (s)',
                value_range=(study.TIMESTEP, MAX_EPISODE_DURATION))
        declare(self, 'command_timeout', 1.0, 'wall time (s) to wait for the torque '
                'answering a joint state before the episode fails', value_range=(0.01, 60.0))
        declare(self, 'start_timeout', 10.0, 'wall time (s) to wait for the first command '
                'of an episode', value_range=(0.1, 600.0))
        declare(self, 'viewing_rate', 60.0, 'whip_state and whip_markers rate in simulation '
                'time (Hz); 0: off', value_range=(0.0, 10000.0))
        declare(self, 'clock_rate', 1000.0, '/clock rate in simulation time (Hz); 0: off',
                value_range=(0.0, 10000.0))
        declare(self, 'frame_id', 'world', 'frame of the shoulder (origin)')
        declare(self, 'poll_window', 0.0, 'wall time (s) to poll for a torque command before '
                'sleeping on it: trades CPU for lockstep latency', value_range=(0.0, 0.01))
        declare(self, 'realtime_factor', 0.0, 'run episodes on the wall clock at this factor '
                'of real time, applying the newest torque (a late one is a deadline miss and '
                'the previous torque is held, as a drive does); 0: lockstep',
                value_range=(0.0, MAX_REALTIME_FACTOR))
        declare(self, 'scored_nodes', study.SCORED_NODES, 'whip nodes (from the tip) that '
                'count for hitting the target; applies at configure',
                value_range=(1, study.WHIP_NODES))
        self.add_on_set_parameters_callback(self._check_parameters)
        self.plant = None

    # -- lifecycle ------------------------------------------------------------------------
    def on_configure(self, state) -> TransitionCallbackReturn:
        """Build the plant and create the topics and the episode service."""
        self.plant = WhipPlant(scored_nodes=self.get_parameter('scored_nodes').value)
        self.timestep_ns = round(self.plant.timestep * 1e9)
        self._state = JointState(name=list(study.JOINT_NAMES))
        self._state_pub = self.create_publisher(JointState, 'joint_states', LOCKSTEP_QOS)
        self._clock_pub = self.create_publisher(Clock, '/clock', 10)
        self._whip_pub = self.create_publisher(WhipState, 'whip_state', 10)
        self._marker_pub = self.create_publisher(MarkerArray, 'whip_markers', 10)
        self._commands = DirectSubscription(self, TorqueCommand, 'torque_command')
        self._service = self.create_service(RunEpisode, '~/run_episode', self._run_episode)
        return TransitionCallbackReturn.SUCCESS

    def _release(self):
        if self.plant is None:
            return
        for publisher in (self._state_pub, self._clock_pub, self._whip_pub, self._marker_pub):
            self.destroy_publisher(publisher)
        self._commands.destroy()
        self.destroy_service(self._service)
        self.plant = None

    def _check_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name in STRUCTURAL_PARAMETERS and self._active:
                return refuse(f'{parameter.name} shapes the plant: deactivate and clean up '
                              'the node, set it, then configure and activate again')
            if parameter.name == 'control_period':
                try:
                    period_steps(parameter.value, study.TIMESTEP)
                except ValueError as error:
                    return refuse(str(error))
        return accept()

    # -- the episode service -------------------------------------------------------------
    def _run_episode(self, request, response):
        start = time.perf_counter()
        if not self._active:
            response.success = False
            response.message = ('whip_plant is inactive: activate it (ros2 lifecycle set '
                                f'{self.get_fully_qualified_name()} activate)')
            return response
        settings = values(self, LIVE_PARAMETERS)
        try:
            movement, target, schedule = self._episode_request(request, settings)
            factor = request.realtime_factor or settings['realtime_factor']
            if not (math.isfinite(factor) and factor <= MAX_REALTIME_FACTOR):
                raise ValueError(f'realtime_factor must be at most {MAX_REALTIME_FACTOR}, '
                                 f'got {factor}')
            stats = DeadlineStats() if factor > 0 else None
            approach = self._run(movement, target, schedule, settings, factor, stats)
        except (ValueError, EpisodeFailed) as error:
            response.success, response.message = False, str(error)
            self.get_logger().error(f'episode failed: {error}')
            return response
        except Exception as error:         # answer the caller whatever went wrong
            response.success, response.message = False, f'episode failed: {error!r}'
            self.get_logger().error(response.message)
            return response
        result = response.result
        result.closest_distance, result.hit = approach.distance, approach.hit
        result.closest_node, result.closest_time = approach.node, approach.time
        result.unstable, result.steps = approach.unstable, approach.steps
        result.wall_s = time.perf_counter() - start
        if stats is not None:
            result.deadline_misses = stats.misses
            result.latency_p50_us = stats.percentile_us(0.5)
            result.latency_p99_us = stats.percentile_us(0.99)
            result.latency_max_us = stats.percentile_us(1.0)
            result.real_time_factor = stats.real_time_factor
        response.success, response.message = True, 'hit' if approach.hit else 'miss'
        return response

    def _episode_request(self, request, settings):
        movement = from_message(request.movement)
        target = [float(v) for v in request.target]
        if len(target) != 3 or not all(math.isfinite(v) for v in target):
            raise ValueError('target must be three finite coordinates x, y, z (m)')
        duration = request.duration or settings['episode_duration']
        period = request.control_period or settings['control_period']
        if not (math.isfinite(duration) and 0 < duration <= MAX_EPISODE_DURATION):
            raise ValueError(f'duration must be in (0, {MAX_EPISODE_DURATION}] s, '
                             f'got {duration}')
        schedule = TickSchedule.for_episode(duration, period, self.plant.timestep)
        return movement, target, schedule

    def _run(self, movement, target, schedule, settings, factor=0.0, stats=None):
        """One episode: the shared tick loop, its torques from the controller.

        In lockstep (factor 0) each tick waits for the command answering its state. In
        real time each tick starts at its wall time (simulated time / factor) and waits
        for its command only until the next tick is due; a command not there by then is a
        deadline miss, and the previous torque is held.
        """
        plant = self.plant
        plant.reset(movement.initial, target)
        self._commands.drain()
        self._state.header.frame_id = settings['frame_id']
        poll = settings['poll_window']
        view_every = _ticks_per(settings['viewing_rate'], schedule, plant.timestep)
        clock_every = _ticks_per(settings['clock_rate'], schedule, plant.timestep)
        effort = [0.0] * study.N_JOINTS
        movement_id = movement.movement_id

        period_wall = schedule.hold * plant.timestep / factor if factor > 0 else 0.0
        clock = {'start': 0.0, 'answered': 0.0}

        def command(tick, q, dq):
            nonlocal effort
            stamp_ns = schedule.stamp_ns(tick)
            if factor > 0 and tick > 0:
                return realtime_command(tick, stamp_ns, q, dq)
            self._publish_state(stamp_ns, q, dq, effort)
            if clock_every and tick % clock_every == 0:
                self._clock_pub.publish(Clock(clock=to_stamp(stamp_ns)))
            timeout = settings['start_timeout'] if tick == 0 else settings['command_timeout']
            effort = self._await_command(stamp_ns, q, dq, effort, timeout, poll, movement_id)
            if tick == 0:                     # real time (if asked) runs from here
                clock['start'] = clock['answered'] = self._heard = time.perf_counter()
            return effort

        def realtime_command(tick, stamp_ns, q, dq):
            nonlocal effort
            due = clock['start'] + tick * period_wall
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            sent = time.perf_counter()
            self._publish_state(stamp_ns, q, dq, effort)
            if clock_every and tick % clock_every == 0:
                self._clock_pub.publish(Clock(clock=to_stamp(stamp_ns)))
            answer = self._command_by(stamp_ns, due + period_wall, movement_id)
            now = time.perf_counter()
            if answer is None:
                stats.misses += 1                 # the previous torque is held
                if now - max(clock['answered'], self._heard) > settings['command_timeout']:
                    raise EpisodeFailed(f'no torque command for {settings["command_timeout"]} '
                                        's of wall time: is the impedance controller running?')
            else:
                effort = answer
                clock['answered'] = now
                stats.latencies.append(now - sent)
            return effort

        def view(tick):
            if tick % view_every == 0:
                self._publish_whip(schedule.stamp_ns(tick))

        approach, ticks = run_ticks(plant, schedule, command, view if view_every else None)
        if stats is not None and ticks > 1:
            simulated = (ticks - 1) * schedule.hold * plant.timestep
            stats.real_time_factor = simulated / max(time.perf_counter() - clock['start'], 1e-9)
        if view_every:
            last = ticks - 1
            self._publish_whip(schedule.stamp_ns(last)
                               + schedule.hold_steps(last) * self.timestep_ns)
        return approach

    def _command_by(self, stamp_ns, deadline, movement_id):
        """The effort answering the state stamped `stamp_ns` if it comes by `deadline`."""
        while True:
            remaining = deadline - time.perf_counter()
            command = self._commands.take(remaining) if remaining > 0 else \
                self._commands.take_now()
            if command is None:
                return None
            self._heard = time.perf_counter()     # the controller is alive, if late
            effort = self._effort_of(command, stamp_ns, movement_id)
            if effort is not None:
                return effort

    def _effort_of(self, command, stamp_ns, movement_id):
        """The effort of a command answering the state stamped `stamp_ns`.

        None for an answer to an earlier state (late or duplicate); EpisodeFailed for a
        command of another movement or a malformed one.
        """
        if to_nanoseconds(command.header.stamp) != stamp_ns:
            return None
        if command.movement_id != movement_id:
            raise EpisodeFailed(
                f'the controller follows another movement (id {command.movement_id}), '
                f"not this episode's (id {movement_id}): give it the movement with "
                'impedance_controller/set_movement first')
        effort = list(command.effort)
        if len(effort) != study.N_JOINTS or not all(math.isfinite(v) for v in effort):
            raise EpisodeFailed(f'malformed torque command at t = {stamp_ns / 1e9:.4f} s: '
                                f'{effort}')
        return effort

    def _publish_state(self, stamp_ns, q, dq, effort):
        state = self._state
        set_stamp(state.header.stamp, stamp_ns)
        state.position, state.velocity, state.effort = q, dq, effort
        self._state_pub.publish(state)

    def _await_command(self, stamp_ns, q, dq, effort, timeout_s, poll_s, movement_id):
        """The effort of the command answering the state stamped `stamp_ns`.

        If no answer comes within RESEND_AFTER the state is published again (a state sent
        before the controller's subscription matched is lost); answers carry the stamp, so a
        duplicate answer is recognised and dropped.
        """
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            command = self._commands.take(min(remaining, RESEND_AFTER), poll_s) \
                if remaining > 0 else None
            if command is None:
                if time.monotonic() < deadline:
                    self._publish_state(stamp_ns, q, dq, effort)
                    continue
                raise EpisodeFailed(
                    f'no torque command answered the joint state at t = {stamp_ns / 1e9:.4f} s '
                    f'within {timeout_s} s: is the impedance controller running '
                    'and following a movement?')
            effort = self._effort_of(command, stamp_ns, movement_id)
            if effort is not None:
                return effort

    def _publish_whip(self, stamp_ns):
        message = WhipState()
        message.header.stamp = to_stamp(stamp_ns)
        message.header.frame_id = self._state.header.frame_id
        message.nodes = [Point(x=x, y=y, z=z) for x, y, z in self.plant.node_positions().tolist()]
        self._whip_pub.publish(message)
        self._marker_pub.publish(scene_markers(self.plant, message.header, message.nodes))


def _marker(header, ident, kind, scale, rgba, points=()):
    marker = Marker(header=header, ns='whip', id=ident, type=kind, action=Marker.ADD)
    marker.scale.x = marker.scale.y = marker.scale.z = scale
    marker.color.r, marker.color.g, marker.color.b, marker.color.a = rgba
    marker.pose.orientation.w = 1.0
    marker.points = list(points)
    return marker


def scene_markers(plant, header, nodes) -> MarkerArray:
    """Arm, whip and target for a 3D view (Foxglove, RViz)."""
    elbow, hand = plant.elbow_position().tolist(), plant.hand_position().tolist()
    arm = [Point(), Point(x=elbow[0], y=elbow[1], z=elbow[2]),
           Point(x=hand[0], y=hand[1], z=hand[2])]
    target = _marker(header, 3, Marker.SPHERE, 2 * plant.params.target_radius,
                     (0.1, 0.6, 0.9, 1.0))
    target.pose.position.x, target.pose.position.y, target.pose.position.z = plant.target.tolist()
    return MarkerArray(markers=[
        _marker(header, 0, Marker.LINE_STRIP, 0.04, (0.2, 0.2, 0.2, 1.0), arm),
        _marker(header, 1, Marker.LINE_STRIP, 0.008, (0.4, 0.3, 0.6, 1.0), arm[2:] + nodes),
        _marker(header, 2, Marker.SPHERE_LIST, 2 * plant.params.whip.node_radius,
                (0.55, 0.2, 0.8, 1.0), nodes),
        target,
    ])


def _ticks_per(rate_hz: float, schedule: TickSchedule, timestep: float) -> int:
    """Ticks between messages at `rate_hz` of simulation time; 0 for a rate of 0 (off)."""
    if rate_hz <= 0:
        return 0
    return max(1, round(1.0 / (rate_hz * schedule.hold * timestep)))


def main(args=None):
    """Run the plant node (unconfigured until a lifecycle manager configures it)."""
    rclpy.init(args=args)
    node = PlantNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
