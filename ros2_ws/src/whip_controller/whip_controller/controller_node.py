"""impedance_controller: joint states in, torque commands out.

Subscribes to sensor_msgs/JointState on `joint_states` and answers each one with a
whip_msgs/TorqueCommand on `torque_command`, stamped with the state's stamp. The movement
to follow is set with the `~/set_movement` service. Kq, Bq and the arm model are parameters
(config/impedance_controller.yaml).
"""
import threading

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from whip_msgs.msg import TorqueCommand
from whip_msgs.srv import SetMovement

from .arm_model import ArmModel
from .direct_subscription import DirectSubscription
from .impedance import STIFFNESS, ImpedanceController
from .trajectory import Movement

JOINT_NAMES = ['shoulder_flexion', 'shoulder_abduction', 'shoulder_rotation', 'elbow']
LOCKSTEP_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
ARM_PARAMETERS = ('upper_arm_length', 'forearm_length', 'upper_arm_mass', 'forearm_mass',
                  'upper_arm_com', 'forearm_com', 'payload_mass', 'gravity')


class ImpedanceControllerNode(Node):
    def __init__(self):
        super().__init__('impedance_controller')
        stiffness = self.declare_parameter(
            'stiffness', [v for row in STIFFNESS for v in row],
            _describe('joint stiffness Kq, 16 numbers row-major (N m/rad)')).value
        damping = self.declare_parameter(
            'damping', [0.0], _describe('joint damping Bq, 16 numbers row-major (N m s/rad); '
                                        '[0.0] means 0.05 Kq')).value
        self.joint_names = list(self.declare_parameter(
            'joint_names', JOINT_NAMES, _describe('arm joints, in the order of Kq')).value)
        defaults = ArmModel()
        arm = ArmModel(**{name: self.declare_parameter(
            name, getattr(defaults, name), _describe(f'arm model: {name} (SI units)')).value
            for name in ARM_PARAMETERS})
        self.controller = ImpedanceController(
            _matrix(stiffness), None if list(damping) == [0.0] else _matrix(damping), arm)
        self.poll_window = self.declare_parameter(
            'poll_window', 0.0, _describe('wall time (s) to poll for the next joint state '
                                             'before sleeping on it: CPU for latency')).value
        self._order = None
        self._state_names = None
        self._command = TorqueCommand(name=self.joint_names)
        self._publisher = self.create_publisher(TorqueCommand, 'torque_command', LOCKSTEP_QOS)
        self._states = DirectSubscription(self, JointState, 'joint_states', LOCKSTEP_QOS)
        self.create_service(SetMovement, '~/set_movement', self._set_movement)
        self._stop = threading.Event()
        self._loop = threading.Thread(target=self._control_loop, daemon=True)
        self._loop.start()

    def _set_movement(self, request, response):
        try:
            movement = Movement.from_params(
                [*request.movement.initial, *request.movement.final, request.movement.duration])
        except ValueError as error:
            response.success, response.message = False, f'movement refused: {error}'
            return response
        self.controller.set_movement(movement)
        response.success, response.message = True, 'following the new movement'
        return response

    def _control_loop(self):
        while not self._stop.is_set() and rclpy.ok(context=self.context):
            state = self._states.take(0.1, self.poll_window)
            if state is not None:
                self._answer(state)

    def _answer(self, state: JointState):
        if self.controller.movement is None:
            self.get_logger().warn('joint state received before any movement was set',
                                   throttle_duration_sec=5.0)
            return
        q, dq = self._arm_state(state)
        if q is None:
            return
        stamp = state.header.stamp
        t = (stamp.sec * 1_000_000_000 + stamp.nanosec) / 1e9
        command = self._command
        command.header.stamp = stamp
        command.effort = self.controller.torque(t, q, dq)
        self._publisher.publish(command)

    def _arm_state(self, state: JointState):
        """q and dq in the controller's joint order, whatever order the driver uses."""
        names = state.name
        if names != self._state_names:
            missing = set(self.joint_names) - set(names)
            if missing or len(state.position) != len(names) or len(state.velocity) != len(names):
                self.get_logger().error(f'joint state lacks {sorted(missing) or "positions"}',
                                        throttle_duration_sec=5.0)
                return None, None
            self._state_names = list(names)
            self._order = [self._state_names.index(n) for n in self.joint_names]
        if self._order == [0, 1, 2, 3]:
            return state.position[:4], state.velocity[:4]
        return [state.position[i] for i in self._order], [state.velocity[i] for i in self._order]

    def destroy_node(self):
        self._stop.set()
        self._loop.join(timeout=1.0)
        super().destroy_node()


def _describe(text):
    from rcl_interfaces.msg import ParameterDescriptor
    return ParameterDescriptor(description=text)


def _matrix(values):
    values = [float(v) for v in values]
    if len(values) != 16:
        raise ValueError(f'a 4x4 matrix needs 16 numbers, got {len(values)}')
    return [values[i:i + 4] for i in range(0, 16, 4)]


def main(args=None):
    rclpy.init(args=args)
    node = ImpedanceControllerNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
