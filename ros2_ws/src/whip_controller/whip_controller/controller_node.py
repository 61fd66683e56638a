"""
impedance_controller: joint states in, torque commands out.

Subscribes to sensor_msgs/JointState on `joint_states` and answers each one with a
whip_msgs/TorqueCommand on `torque_command`, stamped with the state's stamp, or (parameter
`command_output` = forward) with a std_msgs/Float64MultiArray on `effort_controller/commands`
in the order of `joint_names`, as ros2_control's forward effort controller takes it: the same
node drives this plant, mujoco_ros2_control or a real arm's ros2_control driver. The movement
to follow is set with the `~/set_movement` service. Kq, Bq and the arm model are parameters
(config/impedance_controller.yaml in whip_bringup). The answer times per stage go out on
/diagnostics once the answers stop (within a second of an episode's end).

A managed (lifecycle) node: configure builds the controller from its parameters, activate
starts answering joint states, deactivate stops, cleanup releases. Stiffness, damping and
poll_window can change at any time and apply from the next movement (each episode sets
one); the joint names and the arm model apply at the next configure.
"""
import math
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
import rclpy
from rclpy.lifecycle import TransitionCallbackReturn
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, Header
from whip_common.inbox import Drops, joint_state_problem, size_problem
from whip_common.limits import check_gains
from whip_common.liveliness import announce
from whip_common.lockstep import DirectSubscription, LOCKSTEP_QOS
from whip_common.managed import ServingNode
from whip_common.memory import give_back_freed_memory
from whip_common.movement_message import from_message
from whip_common.node_main import run_node
from whip_common.parameters import (
    accept,
    refuse,
    Spec,
)
from whip_common.realtime import apply_setup, FrozenCollector, SETUP
from whip_common.services import REQUEST_QOS
from whip_common.study import JOINT_NAMES, N_JOINTS, STIFFNESS
from whip_common.system_key import command_tag, signature_problem, system_key, SystemKeyError
from whip_common.timing import seconds, StageTimes, to_nanoseconds
from whip_msgs.msg import TorqueCommand
from whip_msgs.srv import SetMovement

from .arm_model import ArmModel
from .impedance import ImpedanceController

# The ArmModel fields that are node parameters, under the same names.
ARM_PARAMETERS = ('upper_arm_length', 'forearm_length', 'upper_arm_mass', 'forearm_mass',
                  'upper_arm_com', 'forearm_com', 'payload_mass', 'gravity')
COMMAND_OUTPUTS = ('torque_command', 'forward')
FORWARD_TOPIC = 'effort_controller/commands'     # ros2_control's forward effort controller
IDENTITY_ORDER = list(range(N_JOINTS))
DEFAULT_DAMPING = [0.0]          # Bq = DAMPING_RATIO Kq
DIAGNOSTICS_PERIOD = 0.5         # s between looks at whether answers have stopped
# The controller's parameters: the gains apply from the next movement, the answer timings
# at once (kept in attributes by _apply_parameters), the rest at the next configure.
PARAMETERS = (
    Spec('stiffness', [v for row in STIFFNESS for v in row], 'joint stiffness Kq, 16 numbers '
         'row-major (N m/rad); applies from the next movement'),
    Spec('damping', DEFAULT_DAMPING, 'joint damping Bq, 16 numbers row-major (N m s/rad); '
         '[0.0] means 0.05 Kq; applies from the next movement'),
    Spec('joint_names', list(JOINT_NAMES), 'arm joints, in the order of Kq; applies at '
         'configure', at_configure=True),
    *(Spec(name, getattr(ArmModel(), name), f'arm model: {name} (SI units); applies at '
           'configure', (0.0, 100.0), at_configure=True) for name in ARM_PARAMETERS),
    Spec('poll_window', 0.0, 'wall time (s) to poll for the next joint state before sleeping '
         'on it: CPU for latency', (0.0, 0.01)),
    Spec('answer_delay', 0.0, 'wall time (s) to wait before each answer: a slower controller, '
         'to study deadline misses in real-time mode', (0.0, 0.1)),
    Spec('command_output', 'torque_command', 'torque_command: whip_msgs/TorqueCommand stamped '
         'with the state it answers; forward: std_msgs/Float64MultiArray on '
         f"{FORWARD_TOPIC} in the order of joint_names (ros2_control's forward effort "
         'controller); applies at configure', at_configure=True),
    *SETUP,
)


class ImpedanceControllerNode(ServingNode):
    """The impedance law as a managed node, answering joint states in a loop of its own."""

    def __init__(self, **node_options):
        """Declare the parameters."""
        super().__init__('impedance_controller', PARAMETERS, **node_options)
        self.controller = None
        self.add_post_set_parameters_callback(self._apply_parameters)
        self._poll_window = self.get_parameter('poll_window').value
        self._answer_delay = self.get_parameter('answer_delay').value
        self._collector = FrozenCollector()
        self._alive = announce(self)          # peers see this process die within a second

    # -- lifecycle ------------------------------------------------------------------------
    def on_configure(self, state) -> TransitionCallbackReturn:
        """Build the controller and its topics and service; start the answer loop."""
        try:
            self._key = system_key()
        except SystemKeyError as error:
            self.get_logger().error(f'configure failed: {error}')
            return TransitionCallbackReturn.FAILURE
        self._signed = (0, b'')              # the last set_movement taken: stamp, signature
        self.joint_names = list(self.get_parameter('joint_names').value)
        self._arm = ArmModel(**{n: self.get_parameter(n).value for n in ARM_PARAMETERS})
        self.controller = self._law()
        self._order = None
        self._state_names = None
        self._forward = self.get_parameter('command_output').value == 'forward'
        if self._forward:
            self._command = Float64MultiArray()
            self._publisher = self.create_publisher(Float64MultiArray, FORWARD_TOPIC,
                                                    LOCKSTEP_QOS)
        else:
            self._command = TorqueCommand(name=self.joint_names)
            self._publisher = self.create_publisher(TorqueCommand, 'torque_command',
                                                    LOCKSTEP_QOS)
        self._states = DirectSubscription(self, JointState, 'joint_states')
        self._renew_states = False     # after an oversized state: free the reader's buffers
        self._service = self.create_service(SetMovement, '~/set_movement', self._set_movement,
                                            qos_profile=REQUEST_QOS)
        self._times, self._reported = StageTimes(('take', 'law', 'publish')), (0, 0)
        self._drops = Drops(lambda line: self.get_logger().warning(line))
        self._diagnostics = self.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._answers_at_tick = 0
        self._diagnostics_timer = self.create_timer(DIAGNOSTICS_PERIOD,
                                                    self._publish_diagnostics_when_idle)
        self._stop = threading.Event()
        self._loop = threading.Thread(target=self.guarded(self._control_loop),
                                      name='the answer loop', daemon=True)
        self._loop.start()
        apply_setup(self, self._collector)
        self._collector.pause()          # the answer loop never collects (if frozen)
        return TransitionCallbackReturn.SUCCESS

    def _release(self):
        if self.controller is None:
            return
        self._stop.set()
        if threading.current_thread() is not self._loop:
            self._loop.join(timeout=1.0)
        self._collector.resume()
        self.destroy_publisher(self._publisher)
        self.destroy_timer(self._diagnostics_timer)
        self.destroy_publisher(self._diagnostics)
        self._states.destroy()
        self.destroy_service(self._service)
        self.controller = None

    def _law(self, movement=None) -> ImpedanceController:
        """Return a controller with the current stiffness and damping parameters."""
        stiffness = self.get_parameter('stiffness').value
        damping = self.get_parameter('damping').value
        controller = ImpedanceController(
            _matrix(stiffness), None if list(damping) == DEFAULT_DAMPING else _matrix(damping),
            self._arm)
        if movement is not None:
            controller.set_movement(movement)
        return controller

    def check_parameters(self, parameters):
        """Refuse an unknown command output and gains that are not a safe 4x4 matrix."""
        for parameter in parameters:
            if parameter.name == 'command_output' and parameter.value not in COMMAND_OUTPUTS:
                return refuse(f'command_output must be one of {", ".join(COMMAND_OUTPUTS)}')
            if parameter.name == 'stiffness' or (parameter.name == 'damping'
                                                 and list(parameter.value) != DEFAULT_DAMPING):
                try:
                    check_gains(_matrix(parameter.value), parameter.name)
                except (TypeError, ValueError) as error:
                    return refuse(f'{parameter.name}: {error}')
        return accept()

    def _apply_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == 'poll_window':
                self._poll_window = parameter.value
            elif parameter.name == 'answer_delay':
                self._answer_delay = parameter.value

    # -- serving --------------------------------------------------------------------------
    def _set_movement(self, request, response):
        try:
            movement = from_message(request.movement)
        except ValueError as error:
            request.movement.submovements = []      # a peer's 100,000 freed, handed back
            give_back_freed_memory()
            response.success, response.message = False, f'movement refused: {error}'
            return response
        signed = (request.stamp_ns, bytes(request.signature))
        problem = signature_problem(self._key, movement, *signed, self._signed)
        if problem:
            self.get_logger().warning(f'set_movement refused: {problem}',
                                      throttle_duration_sec=1.0)
            response.success, response.message = False, f'movement refused: {problem}'
            return response
        self._signed = signed
        self._publish_diagnostics()             # the last movement's answer times
        self._times.clear()
        self._reported = (0, self._drops.total)
        self.controller = self._law(movement)    # the live Kq and Bq, from this movement on
        response.success, response.message = True, 'following the new movement'
        response.controller_sha256 = self.controller.gains_sha256
        if not self._active:
            response.message += ' (inactive: activate the node to answer joint states)'
        return response

    def _control_loop(self):
        while not self._stop.is_set() and rclpy.ok(context=self.context):
            state = self._states.take(0.1, self._poll_window)
            if state is None:
                if self._renew_states:             # idle after an oversized state
                    self._renew_states = False
                    self._states.renew()
            elif not self._active or not self._answer(state):
                self._set_aside(state)

    def _set_aside(self, state: JointState) -> None:
        """Drop an unanswered state too large for any arm, and renew its reader."""
        problem = size_problem(names=state.name, positions=state.position,
                               velocities=state.velocity)
        if problem:
            self._drops.drop(problem)
            self._renew_states = True

    def _publish_diagnostics_when_idle(self):
        """
        Publish once answers have stopped coming (an episode's end), never during them.

        Summing up holds the GIL for a fraction of a millisecond, which the answer loop,
        in the middle of an episode, would wait for: a real-time answer late.
        """
        count = self._times.count
        if count != self._answers_at_tick:
            self._answers_at_tick = count
            return
        self._publish_diagnostics()

    def _publish_diagnostics(self):
        """Return the answer loop's times per stage since the movement was set, on /diagnostics."""
        times = self._times
        count = (times.count, self._drops.total)
        if count == self._reported:
            return
        self._reported = count
        values = [KeyValue(key='answers', value=str(times.count)),
                  KeyValue(key='dropped', value=str(self._drops.total))] + [
            KeyValue(key=key, value=f'{value:.1f}') for key, value in times.summary().items()]
        status = DiagnosticStatus(level=DiagnosticStatus.OK, name=f'{self.get_name()}: answers',
                                  hardware_id=self.get_fully_qualified_name(),
                                  message='times per answer since the last movement was set',
                                  values=values)
        self._diagnostics.publish(DiagnosticArray(header=Header(
            stamp=self.get_clock().now().to_msg()), status=[status]))

    def _answer(self, state: JointState) -> bool:
        """Publish the torque answering a state; False if there is no movement to follow."""
        controller = self.controller               # one read: a swap may happen meanwhile
        if controller is None or controller.movement is None:
            self.get_logger().warning('joint state received before any movement was set',
                                      throttle_duration_sec=5.0)
            return False
        q, dq = self._arm_state(state)
        if q is None:
            return True                            # dropped and counted
        stamp = state.header.stamp
        stamp_ns = to_nanoseconds(stamp)
        t0 = time.perf_counter()
        effort = controller.torque(seconds(stamp_ns), q, dq)
        t1 = time.perf_counter()
        command = self._command
        if self._forward:
            command.data = effort
        else:
            command.header.stamp = stamp
            command.movement_id = movement_id = controller.movement.movement_id
            command.effort = effort
            command.tag = command_tag(self._key, stamp_ns, movement_id, effort)
        if self._answer_delay:
            time.sleep(self._answer_delay)
        t2 = time.perf_counter()
        self._publisher.publish(command)
        times = self._times
        times.record('take', self._states.last_take_s)
        times.record('law', t1 - t0)
        times.record('publish', time.perf_counter() - t2)
        return True

    def _arm_state(self, state: JointState):
        """
        Q and dq in the controller's joint order, whatever order the driver uses.

        (None, None) for a state that cannot be used (inbox.joint_state_problem): dropped
        and counted, never raised into the answer loop.
        """
        names, positions, velocities = state.name, state.position, state.velocity
        problem = joint_state_problem(names, positions, velocities, self.joint_names)
        if problem:
            self._drops.drop(problem)
            self._renew_states |= size_problem(names=names, positions=positions,
                                               velocities=velocities) is not None
            return None, None
        if names != self._state_names:
            self._state_names = list(names)
            self._order = [self._state_names.index(n) for n in self.joint_names]
        if self._order == IDENTITY_ORDER:
            return positions[:N_JOINTS], velocities[:N_JOINTS]
        return [positions[i] for i in self._order], [velocities[i] for i in self._order]


def _matrix(values):
    values = [float(v) for v in values]
    if len(values) != N_JOINTS * N_JOINTS or not all(math.isfinite(v) for v in values):
        raise ValueError(f'a {N_JOINTS}x{N_JOINTS} matrix needs {N_JOINTS * N_JOINTS} finite '
                         f'numbers, got {len(values)}')
    return [values[i:i + N_JOINTS] for i in range(0, len(values), N_JOINTS)]


def main(args=None):
    """Run the controller node (unconfigured until a lifecycle manager configures it)."""
    return run_node(ImpedanceControllerNode, args)
