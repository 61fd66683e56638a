"""
whip_plant: the MuJoCo arm and whip as a ROS 2 node, the stand-in for a robot's driver.

Per control period it publishes the arm's sensor_msgs/JointState on `joint_states`
(stamped with simulation time; /clock, always absolute, follows) and applies the torque
command that answers it, from whip_msgs/TorqueCommand on `torque_command` (stamped with the
state it answers) or, in real time, std_msgs/Float64MultiArray on
`effort_controller/commands` (ros2_control's forward effort controller: the newest command
acts). Where the torque of a tick comes from is a command source (command_sources.py):
lockstep by default (it waits for each answer, so runs are deterministic and equal the
in-process path bit for bit), or a driver's real-time loop (`realtime_factor` > 0).
Episodes are run by the `~/run_episode` service, one at a time: a request that comes
during an episode is answered at once as busy. The whip's node positions go out on
`whip_state`, and arm, whip and target as a visualization_msgs/MarkerArray on
`whip_markers`, at a viewing rate (in real time, in the time a tick leaves). The robot
description (URDF) is published on `robot_description`, as robot_state_publisher does.

A managed (lifecycle) node: configure builds the plant (with the whip of its whip_*
parameters) and applies the real-time setup; activate starts serving episodes. Parameters
are checked when set and apply from the next episode; structural ones at the next configure.
"""
import math
import time

from rclpy.lifecycle import TransitionCallbackReturn
from whip_common import study
from whip_common.episodes import EpisodeFailed, GuardTripped
from whip_common.limits import (
    check_control_period,
    check_rate,
    check_realtime_factor,
    check_target_distance,
    MAX_CONTROL_PERIOD,
    MAX_REALTIME_FACTOR,
    MIN_REALTIME_FACTOR,
)
from whip_common.liveliness import announce
from whip_common.managed import ServingNode
from whip_common.movement_message import from_message
from whip_common.node_main import run_node
from whip_common.parameters import (
    accept,
    names,
    refuse,
    Spec,
    values,
)
from whip_common.realtime import apply_setup, FrozenCollector, SETUP
from whip_common.services import answer_waiting, refuse_waiting, REQUEST_QOS
from whip_common.system_key import system_key, SystemKeyError
from whip_common.tick_loop import run_ticks
from whip_common.timing import period_steps, seconds, TickSchedule
from whip_description.urdf import build_urdf
from whip_msgs.srv import RunEpisode

from .command_sources import LockstepCommands, RealtimeCommands
from .model import ModelParams, WHIP_FIELDS, WhipParams
from .plant import WhipPlant
from .plant_transport import PlantTransport

MAX_EPISODE_DURATION = 10.0   # s of simulation: ~80 MB of sensor samples at 0.1 ms
SWEEP_PERIOD = 1.0            # s between sweeps of the commands queued between episodes


def _whip_specs() -> tuple:
    nominal = WhipParams()
    return tuple(Spec(f'whip_{name}', getattr(nominal, name), f"the plant's whip: {name} "
                      f"({unit}); the controller keeps the study's; applies at configure",
                      (1e-6, 1000.0), at_configure=True) for name, unit in WHIP_FIELDS.items())


# The plant's parameters: those read at the start of every episode apply from the next one;
# those that build the plant or set up the process apply at the next configure.
PARAMETERS = (
    Spec('control_period', study.CONTROL_PERIOD, 'controller period (s), a multiple of the '
         '0.1 ms physics step; torque is held between commands',
         (study.TIMESTEP, MAX_CONTROL_PERIOD)),
    Spec('episode_duration', study.EPISODE_DURATION, 'default episode length (s)',
         (study.TIMESTEP, MAX_EPISODE_DURATION)),
    Spec('command_timeout', 1.0, 'wall time (s) to wait for the torque answering a joint '
         'state before the episode fails', (0.01, 60.0)),
    Spec('start_timeout', 10.0, 'wall time (s) to wait for the first command of an episode',
         (0.1, 600.0)),
    Spec('viewing_rate', study.VIEWING_RATE, 'whip_state and whip_markers rate in simulation '
         'time (Hz); 0: off', (0.0, 10000.0)),
    Spec('camera_rate', 0.0, 'with a motion capture reading whip_state: only the states a '
         'camera at this rate takes of the viewing_rate stream go out (whip_common.timing.'
         "Shutter), whip_markers with them; whip up --mocap sets the stand-in's rate; 0: "
         'every view', (0.0, 10000.0)),
    Spec('clock_rate', study.CLOCK_RATE, '/clock rate in simulation time (Hz); 0: off',
         (0.0, 10000.0)),
    Spec('frame_id', 'world', 'frame of the shoulder (origin)'),
    Spec('poll_window', 0.0, 'wall time (s) to poll for a torque command before sleeping on '
         'it: trades CPU for latency (lockstep and real time; waking a sleeping process costs '
         'hundreds of microseconds on a VM)', (0.0, 0.01)),
    Spec('realtime_factor', 0.0, 'run episodes on the wall clock at this factor of real time, '
         'applying the newest torque (a late one is a deadline miss and the previous torque '
         f'is held, as a drive does), at least {MIN_REALTIME_FACTOR:g}; 0: lockstep',
         (0.0, MAX_REALTIME_FACTOR)),
    Spec('command_delay_ticks', 0, '0: the torque answering the state of tick k acts from '
         'tick k; 1: from tick k + 1, as drivers that overlap the exchange with the next '
         'cycle do (the controller has a whole period)', (0, 1)),
    Spec('max_consecutive_misses', 20, 'real time: more late commands in a row than this '
         "stop the episode (Franka's communication reflex stops at 20)", (1, 100000)),
    Spec('realtime_spin', 0.0002, 'real time: wall time (s) before a tick is due that the '
         'plant spins instead of sleeping (a sleep overshoots)', (0.0, 0.01)),
    Spec('scored_nodes', study.SCORED_NODES, 'whip nodes (from the tip) that count for '
         'hitting the target; applies at configure', (1, study.WHIP_NODES), at_configure=True),
    *_whip_specs(),
    *SETUP,
)


class PlantNode(ServingNode):
    """
    The plant as a managed node: episodes served by `~/run_episode`.

    configure builds the plant from the parameters and creates its topics and service;
    activate starts serving episodes; deactivate stops (after the running episode);
    cleanup releases the plant.
    """

    def __init__(self, **node_options):
        """Declare the parameters (config/whip_plant.yaml in whip_bringup)."""
        super().__init__('whip_plant', PARAMETERS, **node_options)
        self.plant = None
        self._collector = FrozenCollector()
        self._dropped = 0              # commands the last episode dropped
        self._alive = announce(self)          # peers see this process die within a second

    # -- lifecycle ------------------------------------------------------------------------
    def on_configure(self, state) -> TransitionCallbackReturn:
        """Build the plant, create the topics and the episode service, set up the process."""
        setup = values(self, names(PARAMETERS, at_configure=True))
        whip = WhipParams(**{name: setup[f'whip_{name}'] for name in WHIP_FIELDS
                             if name != 'nodes'})
        try:
            key = system_key()
        except SystemKeyError as error:
            self.get_logger().error(f'configure failed: {error}')
            return TransitionCallbackReturn.FAILURE
        self.plant = WhipPlant(ModelParams(whip=whip), scored_nodes=setup['scored_nodes'])
        self._service = self.create_service(RunEpisode, '~/run_episode', self._run_episode,
                                            qos_profile=REQUEST_QOS)
        self._busy = (f'busy: {self.get_fully_qualified_name()} is running an episode (ask '
                      'again when it has answered)')
        self.transport = PlantTransport(self, self.plant, build_urdf(), key,
                                        self._answer_waiting)
        # In the service's (default) group: never beside an episode, which takes its own.
        self._sweeper = self.create_timer(SWEEP_PERIOD, self.transport.sweep)
        apply_setup(self, self._collector)
        return TransitionCallbackReturn.SUCCESS

    def _answer_waiting(self):
        """
        During an episode: refuse episodes and transitions ("busy"), tell the state.

        The executor waits for the episode, so these are answered from its loop.
        """
        refuse_waiting(self._service, self._busy)
        lifecycle = self.lifecycle_services
        answer_waiting(lifecycle['get_state'], lifecycle['get_state'].callback)
        answer_waiting(lifecycle['change_state'], self._refuse_transition)

    def _refuse_transition(self, request, response):
        asked = request.transition.label or request.transition.id
        self.get_logger().warning(f'transition {asked!r} refused: an episode is running (ask '
                                  'again when it has answered)')
        response.success = False
        return response

    def _release(self):
        if self.plant is None:
            return
        self.destroy_timer(self._sweeper)
        self.transport.destroy()
        self.destroy_service(self._service)
        self.plant = None

    def check_parameters(self, parameters):
        """Refuse a control period off the physics step; a factor or a rate out of bounds."""
        for parameter in parameters:
            try:
                if parameter.name == 'control_period':
                    period_steps(parameter.value, study.TIMESTEP)
                elif parameter.name == 'realtime_factor' and parameter.value != 0.0:
                    check_realtime_factor(parameter.value)
                elif parameter.name in ('viewing_rate', 'camera_rate', 'clock_rate'):
                    check_rate(parameter.value, parameter.name)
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
        settings = values(self, names(PARAMETERS, at_configure=False))
        try:
            movement, target, schedule, factor, delay = self._episode_request(request, settings)
            if request.dry_run:
                response.success, response.message = True, 'a valid episode request'
                return response
            self._collector.pause()
            try:
                approach, stats, ticks = self._run(movement, target, schedule, settings,
                                                   factor, delay)
            finally:
                self._collector.resume()
        except (ValueError, EpisodeFailed) as error:
            response.success, response.message = False, str(error)
            self.get_logger().error(f'episode failed: {error}')
            if isinstance(error, GuardTripped):         # what the episode was, up to it
                self._fill_tripped(response.result, error.stats, schedule, delay)
            return response
        except Exception as error:         # answer the caller whatever went wrong
            response.success, response.message = False, f'episode failed: {error!r}'
            self.get_logger().error(response.message)
            return response
        self._fill_result(response.result, approach, stats, schedule, ticks, delay)
        response.result.wall_s = time.perf_counter() - start
        response.success, response.message = True, 'hit' if approach.hit else 'miss'
        return response

    def _fill_tripped(self, result, stats, schedule, delay) -> None:
        """Write a tripped episode's provenance and missed deadlines into its result."""
        for key, value in self.plant.provenance(schedule.duration, schedule.period,
                                                delay).items():
            setattr(result, key, value)
        result.deadline_misses, result.longest_miss_run = stats.misses, stats.longest_run

    def _fill_result(self, result, approach, stats, schedule, ticks, delay) -> None:
        """Write an episode's outcome, provenance and (real time) timing into its result."""
        result.closest_distance, result.hit = approach.distance, approach.hit
        result.closest_node, result.closest_time = approach.node, approach.time
        result.unstable, result.steps = approach.unstable, approach.steps
        result.end_time = seconds(schedule.end_stamp_ns(ticks - 1))
        result.dropped_messages = self._dropped
        provenance = self.plant.provenance(schedule.duration, schedule.period, delay)
        for key, value in provenance.items():
            setattr(result, key, value)
        if stats is not None:
            result.deadline_misses, result.longest_miss_run = stats.misses, stats.longest_run
            result.latency_p50_us = stats.percentile_us(0.5)
            result.latency_p99_us = stats.percentile_us(0.99)
            result.latency_p999_us = stats.percentile_us(0.999)
            result.latency_max_us = stats.percentile_us(1.0)
            result.real_time_factor = stats.real_time_factor
            result.physics_us = stats.outside_s / max(stats.ticks, 1) * 1e6
            result.publish_us = stats.publish_s / max(stats.ticks, 1) * 1e6

    def _episode_request(self, request, settings):
        """(movement, target, schedule, real-time factor, delay) of a request; ValueError."""
        movement = from_message(request.movement)
        target = [float(v) for v in request.target]
        if len(target) != 3 or not all(math.isfinite(v) for v in target):
            raise ValueError('target must be three finite coordinates x, y, z (m)')
        check_target_distance(target)
        duration = request.duration or settings['episode_duration']
        period = request.control_period or settings['control_period']
        if not (math.isfinite(duration) and 0 < duration <= MAX_EPISODE_DURATION):
            raise ValueError(f'duration must be in (0, {MAX_EPISODE_DURATION}] s, '
                             f'got {duration}')
        schedule = TickSchedule.for_episode(duration, check_control_period(period),
                                            self.plant.timestep)
        factor = request.realtime_factor or settings['realtime_factor']
        if factor > 0 or not math.isfinite(factor):
            check_realtime_factor(factor)
        delay = settings['command_delay_ticks'] if request.command_delay_ticks < 0 \
            else request.command_delay_ticks
        if delay not in (0, 1):
            raise ValueError(f'command_delay_ticks must be 0 or 1, got {delay}')
        return movement, target, schedule, max(factor, 0.0), delay

    def _run(self, movement, target, schedule, settings, factor, delay):
        """One episode: the shared tick loop, its torques from a command source."""
        plant, transport = self.plant, self.transport
        plant.reset(movement.initial, target)
        transport.start_episode(schedule, settings, realtime=factor > 0)
        if factor > 0:
            source = RealtimeCommands(
                transport, schedule, movement.movement_id, period_wall=schedule.period / factor,
                start_timeout=settings['start_timeout'],
                command_timeout=settings['command_timeout'], delay_ticks=delay,
                max_consecutive_misses=settings['max_consecutive_misses'],
                controller=transport.controller_name(), spin_s=settings['realtime_spin'],
                poll_s=settings['poll_window'])
        else:
            source = LockstepCommands(
                transport, schedule, movement.movement_id,
                start_timeout=settings['start_timeout'],
                command_timeout=settings['command_timeout'], poll_s=settings['poll_window'],
                delay_ticks=delay, controller=transport.controller_name())
        try:
            approach, ticks = run_ticks(plant, schedule, source, transport.after_step)
        except GuardTripped as error:
            error.stats = source.stats
            raise
        finally:
            self._dropped = source.drops.total
        transport.end_episode(ticks)
        if source.drops.total:
            self.get_logger().warning(f'the episode {source.drops.summary()}')
        stats = source.stats
        if stats is not None and ticks > 1:
            simulated = (ticks - 1) * schedule.period
            stats.real_time_factor = simulated / max(time.perf_counter() - source.start, 1e-9)
        return approach, stats, ticks


def main(args=None):
    """Run the plant node (unconfigured until a lifecycle manager configures it)."""
    return run_node(PlantNode, args)
