"""whip_plant: the MuJoCo arm and whip as a ROS 2 node, run in lockstep with a controller.

Per control period it publishes the arm's sensor_msgs/JointState on `joint_states`
(stamped with simulation time; `clock` follows, i.e. /clock in the root namespace), waits
for the whip_msgs/TorqueCommand on `torque_command` that carries the same stamp, and
applies that torque for the period (the tick loop of whip_common, as in-process). It
never runs ahead of the controller and never waits on the wall clock, so a run is
deterministic and as fast as the machine allows. Episodes are run by the `~/run_episode`
service; the whip's node positions go out on `whip_state`, and arm, whip and target as a
visualization_msgs/MarkerArray on `whip_markers`, at a viewing rate.
"""
import math
import time

import rclpy
from geometry_msgs.msg import Point
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import Marker, MarkerArray
from whip_common import study
from whip_common.lockstep import LOCKSTEP_QOS, DirectSubscription, set_stamp, to_stamp
from whip_common.movement import Movement
from whip_common.parameters import declare
from whip_common.tick_loop import run_ticks
from whip_common.timing import TickSchedule, to_nanoseconds
from whip_msgs.msg import TorqueCommand, WhipState
from whip_msgs.srv import RunEpisode

from .plant import WhipPlant

RESEND_AFTER = 0.1   # s of wall time


class EpisodeFailed(Exception):
    """An episode could not be run to its end (no controller, a malformed command)."""


class PlantNode(Node):
    """The plant as a node: lockstep episodes served by `~/run_episode`."""

    def __init__(self, **node_options):
        """Declare the parameters (config/whip_plant.yaml in whip_bringup), build the plant."""
        super().__init__('whip_plant', **node_options)
        p = self._parameter
        self.control_period = p('control_period', study.CONTROL_PERIOD, 'controller period '
                                '(s), a multiple of the 0.1 ms physics step; torque is held '
                                'between commands')
        self.duration = p('episode_duration', study.EPISODE_DURATION, 'default episode '
                          'length (s)')
        self.command_timeout = p('command_timeout', 1.0, 'wall time (s) to wait for the '
                                 'torque answering a joint state before the episode fails')
        self.start_timeout = p('start_timeout', 10.0, 'wall time (s) to wait for the first '
                               'command of an episode, which may include discovery')
        self.viewing_rate = p('viewing_rate', 60.0, 'whip_state rate in simulation time (Hz)')
        self.clock_rate = p('clock_rate', 1000.0, '/clock rate in simulation time (Hz)')
        self.frame_id = p('frame_id', 'world', 'frame of the shoulder (origin)')
        self.poll_window = p('poll_window', 0.0, 'wall time (s) to poll for a torque command '
                             'before sleeping on it: trades CPU for lockstep latency')
        self.plant = WhipPlant(scored_nodes=p('scored_nodes', study.SCORED_NODES, 'whip nodes '
                                              '(from the tip) that count for hitting the '
                                              'target'))
        self.timestep_ns = round(self.plant.timestep * 1e9)
        self._state = JointState(name=list(study.JOINT_NAMES))
        self._state.header.frame_id = self.frame_id
        self._state_pub = self.create_publisher(JointState, 'joint_states', LOCKSTEP_QOS)
        self._clock_pub = self.create_publisher(Clock, 'clock', 10)   # /clock, or per namespace
        self._whip_pub = self.create_publisher(WhipState, 'whip_state', 10)
        self._marker_pub = self.create_publisher(MarkerArray, 'whip_markers', 10)
        self._commands = DirectSubscription(self, TorqueCommand, 'torque_command')
        self.create_service(RunEpisode, '~/run_episode', self._run_episode)

    def _parameter(self, name, default, description):
        return declare(self, name, default, description)

    # -- the episode service -------------------------------------------------------------
    def _run_episode(self, request, response):
        start = time.perf_counter()
        try:
            movement, target, schedule = self._episode_request(request)
            approach = self._run(movement, target, schedule)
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
        response.success, response.message = True, 'hit' if approach.hit else 'miss'
        return response

    def _episode_request(self, request):
        m = request.movement
        movement = Movement.from_parts(m.initial, m.final, m.duration)
        target = [float(v) for v in request.target]
        if len(target) != 3 or not all(math.isfinite(v) for v in target):
            raise ValueError('target must be three finite coordinates x, y, z (m)')
        duration = request.duration or self.duration
        period = request.control_period or self.control_period
        if not (math.isfinite(duration) and duration > 0):
            raise ValueError(f'duration must be positive, got {duration}')
        schedule = TickSchedule.for_episode(duration, period, self.plant.timestep)
        return movement, target, schedule

    def _run(self, movement, target, schedule):
        """One lockstep episode: the shared tick loop, its torques from the controller."""
        plant = self.plant
        plant.reset(movement.initial, target)
        self._commands.drain()
        view_every = _ticks_per(1.0 / self.viewing_rate, schedule, plant.timestep)
        clock_every = _ticks_per(1.0 / self.clock_rate, schedule, plant.timestep)
        effort = [0.0] * study.N_JOINTS

        def command(tick, q, dq):
            nonlocal effort
            stamp_ns = schedule.stamp_ns(tick)
            self._publish_state(stamp_ns, q, dq, effort)
            if tick % clock_every == 0:
                self._clock_pub.publish(Clock(clock=to_stamp(stamp_ns)))
            timeout = self.start_timeout if tick == 0 else self.command_timeout
            effort = self._await_command(stamp_ns, q, dq, effort, timeout)
            return effort

        def view(tick):
            if tick % view_every == 0:
                self._publish_whip(schedule.stamp_ns(tick))

        approach, ticks = run_ticks(plant, schedule, command, view)
        last = ticks - 1
        self._publish_whip(schedule.stamp_ns(last) + schedule.hold_steps(last) * self.timestep_ns)
        return approach

    def _publish_state(self, stamp_ns, q, dq, effort):
        state = self._state
        set_stamp(state.header.stamp, stamp_ns)
        state.position, state.velocity, state.effort = q, dq, effort
        self._state_pub.publish(state)

    def _await_command(self, stamp_ns, q, dq, effort, timeout_s):
        """The effort of the command answering the state stamped `stamp_ns`.

        If no answer comes within RESEND_AFTER the state is published again (a state sent
        before the controller's subscription matched is lost); answers carry the stamp, so a
        duplicate answer is recognised and dropped.
        """
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            command = self._commands.take(min(remaining, RESEND_AFTER), self.poll_window) \
                if remaining > 0 else None
            if command is None:
                if time.monotonic() < deadline:
                    self._publish_state(stamp_ns, q, dq, effort)
                    continue
                raise EpisodeFailed(
                    f'no torque command answered the joint state at t = {stamp_ns / 1e9:.4f} s '
                    f'within {timeout_s} s: is the impedance controller running '
                    'and following a movement?')
            if to_nanoseconds(command.header.stamp) != stamp_ns:
                continue                     # a late or duplicate answer to an earlier state
            effort = list(command.effort)
            if len(effort) != study.N_JOINTS or not all(math.isfinite(v) for v in effort):
                raise EpisodeFailed(f'malformed torque command at t = {stamp_ns / 1e9:.4f} s: '
                                    f'{effort}')
            return effort

    def _publish_whip(self, stamp_ns):
        message = WhipState()
        message.header.stamp = to_stamp(stamp_ns)
        message.header.frame_id = self.frame_id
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


def _ticks_per(interval: float, schedule: TickSchedule, timestep: float) -> int:
    return max(1, round(interval / (schedule.hold * timestep)))


def main(args=None):
    """Run the plant node until Ctrl-C or shutdown."""
    rclpy.init(args=args)
    node = PlantNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
