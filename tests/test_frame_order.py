"""
A throw's frames are kept in the order they came, whatever the executor's threads.

The optimiser spins on several threads. A frame subscription in a reentrant group let a
later frame be kept while an earlier one was still being read: the wait for a throw's last
frame then ended with that earlier one missing (a strike over the nodes, under load, came
out one frame short of the same strike in-process). Here a peer process sends a throw's
whip_state frames, every seventh one read slowly, to NodeThrows on a four-thread executor:
the throw must see every frame.
"""
import subprocess
import sys
import threading
from types import SimpleNamespace

import pytest
import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger
from whip_common.services import call
from whip_optimizer import node_throws

FRAMES = 200                  # one every ms: a 0.2 s throw
SLOW_EVERY, SLOW_S = 7, 0.03
PEER = f"""
import rclpy
from rclpy.node import Node
from std_srvs.srv import Trigger
from whip_msgs.msg import WhipState
from geometry_msgs.msg import Point
from whip_optimizer.node_throws import FRAMES_QOS

rclpy.init()
node = Node('frames_peer')
states = node.create_publisher(WhipState, 'whip_state', FRAMES_QOS)


def throw(request, response):
    for k in range({FRAMES} + 1):
        message = WhipState(nodes=[Point(x=0.1 * i, y=0.0, z=k * 1e-3) for i in range(25)])
        message.header.stamp.nanosec = k * 1_000_000
        states.publish(message)
    response.success = True
    return response


node.create_service(Trigger, 'throw', throw)
try:
    rclpy.spin(node)
except Exception:
    pass
"""


class PeerEpisodes:
    """What NodeThrows asks of NodeEpisodes, with the peer's `throw` as the episode."""

    namespace, duration, control_period = '', 1.0, 0.001

    def __init__(self, node):
        self.node = node
        self._throw = node.create_client(Trigger, 'throw')

    def plant_parameter(self, name):
        assert name == 'realtime_factor'
        return -1.0               # lockstep

    def run(self, movement, xyz):
        assert call(self._throw, Trigger.Request(), 20.0).success
        return SimpleNamespace(end_time=FRAMES * 1e-3)


@pytest.fixture
def peer(isolated_ros_domain):
    """Run the frames peer in a process of its own; end it after."""
    process = subprocess.Popen([sys.executable, '-c', PEER])
    yield process
    process.kill()
    process.wait(10)


@pytest.fixture
def node():
    """Give a node spun by a four-thread executor, as the optimiser's is."""
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node('whip_test_frame_order', context=context)
    executor = MultiThreadedExecutor(num_threads=4, context=context)
    executor.add_node(node)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    yield node
    executor.shutdown()
    spinner.join(timeout=5.0)
    node.destroy_node()
    rclpy.shutdown(context=context)


@pytest.mark.timeout(120)
def test_a_throw_sees_every_frame_when_some_are_read_slowly(peer, node, monkeypatch):
    read = node_throws.deserialize_message
    reads, begun = [0], threading.Condition()

    def slowly_now_and_then(data, kind):
        with begun:
            reads[0] += 1
            mine = reads[0]
            begun.notify_all()
            if mine % SLOW_EVERY == 0:        # later frames' reads may overtake this one
                begun.wait_for(lambda: reads[0] >= mine + SLOW_EVERY, timeout=SLOW_S)
        return read(data, kind)

    monkeypatch.setattr(node_throws, 'deserialize_message', slowly_now_and_then)
    throws = node_throws.NodeThrows(PeerEpisodes(node))
    try:
        for _ in range(2):
            _, frames = throws.throw(None, None)
            assert len(frames.stamps_ns) == FRAMES + 1
            assert list(frames.stamps_ns) == [k * 1_000_000 for k in range(FRAMES + 1)]
    finally:
        throws.destroy()
