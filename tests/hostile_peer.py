"""
A hostile peer on the system's domain, as a process of its own (tests/test_hostile.py).

    python tests/hostile_peer.py MODE [--movement-id N] [--count N] [--seconds S]

Modes (each publishes as fast as it can for `seconds`, or `count` messages):
- bad-states: JointStates with the system's joint names and 2 positions, or a position of
  inf, on joint_states (once stopped the controller's answer loop for good);
- future-states: well-formed JointStates stamped ahead of any episode, on joint_states;
- forged-commands: TorqueCommands carrying the movement id and stamps ahead, efforts of
  +-20 N m, on torque_command;
- fuzz: random JointStates, TorqueCommands, Float64MultiArrays and WhipStates of random
  shapes and values on every topic the nodes take;
- huge-states, huge-commands: JointStates or TorqueCommands of `--size` values (100 MB at
  13 M), on joint_states or torque_command, sent once a node reads the topic;
- huge-frames: WhipStates of `--size` nodes (1.9 MB at 80,000) on whip_state, sent once a
  node reads it (the optimiser, while it strikes);
- description: a URDF of its own on robot_description (transient local, as the plant's);
- forged-movements: set_movement calls to the controller, one every 20 ms (`--rate`), of
  the Table 1 row 3 movement made longer, stamped now and signed with a key of its own
  (prints `refused N` of the answers, `sent N` of the calls);
- huge-movements: set_movement calls of the row 3 movement with `--size` submovements
  (5 MB at 100,000), each answered before the next (prints as forged-movements).
Prints `ready` once its publishers exist and `sent N` at the end; `--rate` paces it.
"""
import argparse
import faulthandler
from functools import lru_cache
import math
import random
import sys
import threading
import time

from geometry_msgs.msg import Point
import rclpy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from whip_common.lockstep import LOCKSTEP_QOS, to_stamp, wait_until
from whip_common.study import JOINT_NAMES
from whip_msgs.msg import TorqueCommand, WhipState
from whip_sim.plant_transport import DESCRIPTION_QOS

VALUES = (0.0, 1.0, -1.0, 1e300, -1e300, math.inf, -math.inf, math.nan, 5e-324)


def bad_state(rng, k):
    state = JointState(name=list(JOINT_NAMES))
    if k % 2:
        state.position, state.velocity = [0.1, 0.2], [0.0, 0.0]
    else:
        state.position, state.velocity = [0.1, math.inf, 0.0, 0.3], [0.0] * 4
    state.header.stamp = to_stamp(rng.randrange(0, 2_100_000_000, 100_000))
    return 'joint_states', state


def future_state(rng, k):
    state = JointState(name=list(JOINT_NAMES), position=[-0.9, 1.0, 0.0, 1.4],
                       velocity=[0.0] * 4)
    state.header.stamp = to_stamp(100_000 * (k % 21_000))
    return 'joint_states', state


def forged_command(rng, k, movement_id):
    command = TorqueCommand(name=list(JOINT_NAMES), movement_id=movement_id,
                            effort=[rng.choice((20.0, -20.0)) for _ in JOINT_NAMES])
    command.header.stamp = to_stamp(100_000 * (k % 21_000))
    return 'torque_command', command


def fuzz(rng, k, movement_id):
    def numbers(n):
        return [rng.choice(VALUES) if rng.random() < 0.3 else rng.uniform(-50, 50)
                for _ in range(n)]
    kind = k % 4
    if kind == 0:
        names = rng.choice([list(JOINT_NAMES), list(JOINT_NAMES)[:2], ['x'] * 4,
                            list(reversed(JOINT_NAMES)), []])
        state = JointState(name=names, position=numbers(rng.randrange(0, 7)),
                           velocity=numbers(rng.randrange(0, 7)))
        state.header.stamp = to_stamp(rng.randrange(0, 3_000_000_000))
        return 'joint_states', state
    if kind == 1:
        command = TorqueCommand(name=rng.choice([list(JOINT_NAMES), ['a']]),
                                movement_id=rng.choice([movement_id, rng.randrange(2**32)]),
                                effort=numbers(rng.randrange(0, 7)))
        command.header.stamp = to_stamp(rng.randrange(0, 3_000_000_000, 100_000))
        return 'torque_command', command
    if kind == 2:
        return 'effort_controller/commands', Float64MultiArray(data=numbers(rng.randrange(7)))
    frame = WhipState(nodes=[Point(x=v, y=v, z=v) for v in numbers(rng.randrange(0, 30))])
    frame.header.stamp = to_stamp(rng.randrange(0, 3_000_000_000))
    return 'whip_state', frame


@lru_cache(maxsize=None)
def huge(kind, size):
    """One message of `size` values, built once (13 M values take a while)."""
    if kind is JointState:
        return JointState(name=list(JOINT_NAMES), position=[0.0] * size, velocity=[0.0] * 4)
    if kind is WhipState:
        return WhipState(nodes=[Point(x=0.1, y=0.0, z=0.0)] * size)
    return TorqueCommand(name=list(JOINT_NAMES), effort=[0.0] * size)


def huge_state(rng, k, size):
    return 'joint_states', huge(JointState, size)


def huge_command(rng, k, size):
    return 'torque_command', huge(TorqueCommand, size)


def huge_frame(rng, k, size):
    frame = huge(WhipState, size)
    frame.header.stamp = to_stamp(1_000_000 * (k + 1))
    return 'whip_state', frame


def description(rng, k, size):
    return 'robot_description', String(data='<robot name="not_the_plant"/>')


MODES = {'bad-states': bad_state, 'future-states': future_state,
         'forged-commands': forged_command, 'fuzz': fuzz, 'huge-states': huge_state,
         'huge-commands': huge_command, 'huge-frames': huge_frame,
         'description': description}
TYPES = {'joint_states': JointState, 'torque_command': TorqueCommand,
         'effort_controller/commands': Float64MultiArray, 'whip_state': WhipState,
         'robot_description': String}
QOS = {'robot_description': DESCRIPTION_QOS}
CALL_RATE = 50.0               # forged-movements: a set_movement call every 20 ms


def paced(args, rate: float):
    """Yield 1, 2, ... for each message or call: `--count` of them, or for `--seconds`."""
    sent, deadline = 0, time.monotonic() + args.seconds
    while (args.count and sent < args.count) or (not args.count and time.monotonic() < deadline):
        sent += 1
        yield sent
        if rate:
            time.sleep(1.0 / rate)
        elif sent % 50 == 0:
            time.sleep(0.001)          # let the middleware deliver


def set_movement_calls(node, args, movement_request, rate: float) -> int:
    """Call set_movement with `movement_request(k)` as paced; print the refused and sent."""
    from rclpy.executors import SingleThreadedExecutor
    from whip_common.services import call, REQUEST_QOS, ServiceFailed
    from whip_msgs.srv import SetMovement
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    client = node.create_client(SetMovement, '/impedance_controller/set_movement',
                                qos_profile=REQUEST_QOS)
    print('ready', flush=True)
    sent = refused = 0
    for sent in paced(args, rate):
        try:
            refused += not call(client, movement_request(sent - 1), 30.0).success
        except ServiceFailed:
            pass
    print(f'refused {refused}', flush=True)
    print(f'sent {sent}', flush=True)
    executor.shutdown()
    spinner.join(5.0)
    node.destroy_node()
    rclpy.shutdown()
    return 0


def forged_movements(node, args) -> int:
    """Call set_movement every 20 ms with a movement signed by another key."""
    from whip_common.movement import Movement
    from whip_common.movement_message import to_message
    from whip_common.study import TABLE1
    from whip_common.system_key import sign_movement
    from whip_msgs.srv import SetMovement
    forged = Movement.from_params([*TABLE1[3][:-1], TABLE1[3][-1] * 1.2])
    key = bytes(random.Random(args.seed).randrange(256) for _ in range(32))

    def request(k):
        stamp_ns, signature = sign_movement(key, forged)
        return SetMovement.Request(movement=to_message(forged), stamp_ns=stamp_ns,
                                   signature=list(signature))
    return set_movement_calls(node, args, request, args.rate or CALL_RATE)


def huge_movements(node, args) -> int:
    """Call set_movement, each call answered before the next, with `--size` submovements."""
    from whip_common.movement import Movement
    from whip_common.movement_message import to_message
    from whip_common.study import TABLE1
    from whip_msgs.msg import Submovement
    from whip_msgs.srv import SetMovement
    message = to_message(Movement.from_params(TABLE1[3]))
    message.submovements = [Submovement(target=[0.0] * 4, duration=0.5, onset=0.1)
                            for _ in range(args.size)]
    return set_movement_calls(node, args, lambda k: SetMovement.Request(movement=message),
                              args.rate)


CALLS = {'forged-movements': forged_movements, 'huge-movements': huge_movements}


def main() -> int:
    faulthandler.enable()                # a crash in C says where, as the nodes' do
    parser = argparse.ArgumentParser()
    parser.add_argument('mode', choices=[*MODES, *CALLS])
    parser.add_argument('--movement-id', type=int, default=0)
    parser.add_argument('--count', type=int, default=0, help='messages (0: until --seconds)')
    parser.add_argument('--seconds', type=float, default=10.0)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--rate', type=float, default=0.0, help='messages a second (0: fast)')
    parser.add_argument('--size', type=int, default=13_000_000, help='values of a huge one')
    args = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node('hostile_peer')
    if args.mode in CALLS:
        return CALLS[args.mode](node, args)
    publishers = {}                      # only the topics the mode writes

    rng = random.Random(args.seed)
    make = MODES[args.mode]
    extra = () if args.mode in ('bad-states', 'future-states') else (
        (args.size,) if args.mode.startswith('huge') or args.mode == 'description'
        else (args.movement_id,))
    for topic, message in (make(rng, k, *extra) for k in range(8)):   # every topic it writes
        if topic not in publishers:
            publishers[topic] = node.create_publisher(TYPES[topic], topic,
                                                      QOS.get(topic, LOCKSTEP_QOS))
    if args.mode.startswith('huge'):      # a few messages: none sent before a node reads
        wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()), 10.0)
    print('ready', flush=True)
    sent = 0
    for sent in paced(args, args.rate):
        topic, message = make(rng, sent - 1, *extra)
        publishers[topic].publish(message)
    time.sleep(0.5)
    print(f'sent {sent}', flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
