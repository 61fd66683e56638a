"""impedance_controller: joint states in, torque commands out.

Subscribes to sensor_msgs/JointState on `joint_states` and answers each one with a
whip_msgs/TorqueCommand on `torque_command`, stamped with the state's stamp. The movement
to follow is set with the `~/set_movement` service. Kq, Bq and the arm model are parameters
(config/impedance_controller.yaml in whip_bringup).
"""
import threading

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState
from whip_common.lockstep import LOCKSTEP_QOS, DirectSubscription
from whip_common.movement import Movement
from whip_common.parameters import declare
from whip_common.study import JOINT_NAMES, N_JOINTS
from whip_common.timing import seconds, to_nanoseconds
from whip_msgs.msg import TorqueCommand
from whip_msgs.srv import SetMovement

from .arm_model import ArmModel
from .impedance import STIFFNESS, ImpedanceController

# The ArmModel fields that are node parameters, under the same names.
ARM_PARAMETERS = ('upper_arm_length', 'forearm_length', 'upper_arm_mass', 'forearm_mass',
                  'upper_arm_com', 'forearm_com', 'payload_mass', 'gravity')
IDENTITY_ORDER = list(range(N_JOINTS))


class ImpedanceControllerNode(Node):
    """The impedance law as a node, answering every joint state in a loop of its own."""

    def __init__(self, **node_options):
        """Declare the parameters, build the law, start answering joint states."""
        super().__init__('impedance_controller', **node_options)
        stiffness = declare(self, 'stiffness', [v for row in STIFFNESS for v in row],
                            'joint stiffness Kq, 16 numbers row-major (N m/rad)')
        damping = declare(self, 'damping', [0.0], 'joint damping Bq, 16 numbers row-major '
                          '(N m s/rad); [0.0] means 0.05 Kq')
        self.joint_names = list(declare(self, 'joint_names', list(JOINT_NAMES),
                                        'arm joints, in the order of Kq'))
        defaults = ArmModel()
        arm = ArmModel(**{name: declare(self, name, getattr(defaults, name),
                                        f'arm model: {name} (SI units)')
                          for name in ARM_PARAMETERS})
        self.controller = ImpedanceController(
            _matrix(stiffness), None if list(damping) == [0.0] else _matrix(damping), arm)
        self.poll_window = declare(self, 'poll_window', 0.0, 'wall time (s) to poll for the '
                                   'next joint state before sleeping on it: CPU for latency')
        self._order = None
        self._state_names = None
        self._command = TorqueCommand(name=self.joint_names)
        self._publisher = self.create_publisher(TorqueCommand, 'torque_command', LOCKSTEP_QOS)
        self._states = DirectSubscription(self, JointState, 'joint_states')
        self.create_service(SetMovement, '~/set_movement', self._set_movement)
        self._stop = threading.Event()
        self._loop = threading.Thread(target=self._control_loop, daemon=True)
        self._loop.start()

    def _set_movement(self, request, response):
        try:
            m = request.movement
            movement = Movement.from_parts(m.initial, m.final, m.duration)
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
            self.get_logger().warning('joint state received before any movement was set',
                                      throttle_duration_sec=5.0)
            return
        q, dq = self._arm_state(state)
        if q is None:
            return
        stamp = state.header.stamp
        command = self._command
        command.header.stamp = stamp
        command.effort = self.controller.torque(seconds(to_nanoseconds(stamp)), q, dq)
        self._publisher.publish(command)

    def _arm_state(self, state: JointState):
        """Q and dq in the controller's joint order, whatever order the driver uses."""
        names = state.name
        if names != self._state_names:
            missing = set(self.joint_names) - set(names)
            if missing or len(state.position) != len(names) or len(state.velocity) != len(names):
                self.get_logger().error(f'joint state lacks {sorted(missing) or "positions"}',
                                        throttle_duration_sec=5.0)
                return None, None
            self._state_names = list(names)
            self._order = [self._state_names.index(n) for n in self.joint_names]
        if self._order == IDENTITY_ORDER:
            return state.position[:N_JOINTS], state.velocity[:N_JOINTS]
        return [state.position[i] for i in self._order], [state.velocity[i] for i in self._order]

    def destroy_node(self):
        """Stop the control loop, then the node."""
        self._stop.set()
        self._loop.join(timeout=1.0)
        super().destroy_node()


def _matrix(values):
    values = [float(v) for v in values]
    if len(values) != N_JOINTS * N_JOINTS:
        raise ValueError(f'a {N_JOINTS}x{N_JOINTS} matrix needs {N_JOINTS * N_JOINTS} '
                         f'numbers, got {len(values)}')
    return [values[i:i + N_JOINTS] for i in range(0, len(values), N_JOINTS)]


def main(args=None):
    """Run the controller node until Ctrl-C or shutdown."""
    rclpy.init(args=args)
    node = ImpedanceControllerNode()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
