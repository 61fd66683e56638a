"""The live view: a WebSocket client subscribes to the Foxglove server and decodes what comes."""
import json
import struct
import time

import pytest
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from websockets.sync.client import connect
from whip_common.lockstep import wait_until
from whip_msgs.msg import OptimiseProgress
from whip_tools.ros_client import ros_node
from whip_tools.view import LiveView, VIEW_TOPICS

PROTOCOL = 'foxglove.sdk.v1'         # the subprotocol foxglove-sdk's server speaks
MESSAGE_DATA = 0x01            # the binary opcode of a message (Foxglove WebSocket protocol)
QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture(scope='module')
def view(isolated_ros_domain):
    with ros_node('whip_view_test') as node:
        live = LiveView(node, port=0)                  # any free port
        try:
            yield node, live
        finally:
            live.stop()


def test_a_websocket_client_gets_the_channels_and_decodes_their_messages(view):
    node, live = view
    with connect(f'ws://127.0.0.1:{live.port}', subprotocols=[PROTOCOL],
                 open_timeout=10) as socket:
        channels = {}
        deadline = time.monotonic() + 10
        while set(channels) != set(VIEW_TOPICS):
            assert time.monotonic() < deadline, channels
            frame = socket.recv(timeout=10)
            if isinstance(frame, str) and json.loads(frame)['op'] == 'advertise':
                for channel in json.loads(frame)['channels']:
                    channels[channel['topic']] = channel
        for topic, channel in channels.items():       # ROS 2 schemas, CDR messages
            assert channel['encoding'] == 'cdr' and channel['schemaEncoding'] == 'ros2msg'
        assert channels['/joint_states']['schemaName'] == 'sensor_msgs/msg/JointState'
        assert 'float64 best_l_star' in channels['/optimise/progress']['schema']
        by_id = {1: '/joint_states', 2: '/optimise/progress'}
        socket.send(json.dumps({'op': 'subscribe', 'subscriptions': [
            {'id': sid, 'channelId': channels[topic]['id']} for sid, topic in by_id.items()]}))
        states = node.create_publisher(JointState, '/joint_states', QOS)
        progress = node.create_publisher(OptimiseProgress, '/optimise/progress', QOS)
        assert wait_until(lambda: states.get_subscription_count() and
                          progress.get_subscription_count(), 10.0)
        # Probes until the first message comes through: then the subscription is in place.
        deadline = time.monotonic() + 10
        while True:
            assert time.monotonic() < deadline, 'no message through the view'
            states.publish(JointState(name=['probe'], position=[0.0], velocity=[0.0]))
            try:
                frame = socket.recv(timeout=0.2)
            except TimeoutError:
                continue
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                break
        for i in range(5):
            states.publish(JointState(name=['a'], position=[0.1 * i], velocity=[0.0]))
            progress.publish(OptimiseProgress(evaluation=i + 1, l_star=1.0 / (i + 1)))
        got = {topic: [] for topic in by_id.values()}
        deadline = time.monotonic() + 10
        while any(len(v) < 5 for v in got.values()):
            assert time.monotonic() < deadline, got
            frame = socket.recv(timeout=10)
            if isinstance(frame, bytes) and frame[0] == MESSAGE_DATA:
                subscription, _ = struct.unpack_from('<IQ', frame, 1)
                topic = by_id[subscription]
                kind = JointState if topic == '/joint_states' else OptimiseProgress
                message = deserialize_message(frame[13:], kind)
                if kind is OptimiseProgress or message.name != ['probe']:
                    got[topic].append(message)
    assert [m.position[0] for m in got['/joint_states']] == [0.1 * i for i in range(5)]
    assert [m.evaluation for m in got['/optimise/progress']] == [1, 2, 3, 4, 5]
    assert live.relayed >= 10
