"""Bags from a real recorder process, reopened by independent readers; replay; crashes."""
import os
import signal
import subprocess

from geometry_msgs.msg import Point
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap_ros2.decoder import DecoderFactory
import pytest
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from whip_bag.bag import decode_messages, read_messages
from whip_common.lockstep import wait_until
from whip_msgs.msg import TorqueCommand, WhipState
from whip_tools.launcher import executable
from whip_tools.ros_client import ros_node

# KEEP_ALL + RELIABLE: the publishers block rather than drop, so the recorder sees every
# message however loaded the machine is (these tests are about the bag, not DDS history).
QOS = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
TOPICS = {'/joint_states': JointState, '/torque_command': TorqueCommand, '/whip_state': WhipState}


@pytest.fixture(scope='module')
def node(isolated_ros_domain):
    with ros_node('whip_bag_test') as test_node:
        yield test_node


STARTED = []                  # the recorders a test started, ended after it


@pytest.fixture(autouse=True)
def one_recorder_at_a_time(node):
    """
    Start with no reader of the topics in the graph; end every recorder the test started.

    A stopped recorder's readers stay matched until discovery drops them: publishers that
    matched one took it for the new recorder and signalled that before it had even started
    Python (it died of SIGINT with no output). A recorder a failure left running is ended.
    """
    assert wait_until(lambda: not any(node.count_subscribers(t) for t in TOPICS), 30.0), \
        'a reader of the topics lingers'
    yield
    while STARTED:
        process = STARTED.pop()
        if process.poll() is None:
            process.kill()
        process.wait(10)


def start_recorder(directory, name, topics=tuple(TOPICS)):
    command = [executable('whip_bag', 'recorder'), '--ros-args',
               '-p', f'output_dir:={directory}', '-p', f'bag_name:={name}',
               '-p', f'topics:=[{",".join(topics)}]']
    STARTED.append(subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                    text=True, env={**os.environ, 'PYTHONFAULTHANDLER': '1'}))
    return STARTED[-1]


def sample(topic, i, nodes=3):
    if topic == '/joint_states':
        message = JointState(name=['a', 'b', 'c', 'd'], position=[i * 0.1, 1.0, 2.0, 3.0],
                             velocity=[float(i)] * 4)
    elif topic == '/torque_command':
        message = TorqueCommand(name=['a', 'b', 'c', 'd'], effort=[i * 0.5, -1.0, 0.0, 2.5])
    else:
        message = WhipState(nodes=[Point(x=float(i), y=float(k), z=-0.072 * k)
                                   for k in range(nodes)])
    message.header.stamp.sec, message.header.stamp.nanosec = i, 1000 * i
    return message


def publish_samples(node, count, nodes=3, topics=tuple(TOPICS)):
    publishers = {topic: node.create_publisher(TOPICS[topic], topic, QOS) for topic in topics}
    assert wait_until(lambda: all(p.get_subscription_count() for p in publishers.values()),
                      15.0), 'the recorder never subscribed'
    sent = {topic: [] for topic in topics}
    for i in range(count):
        for topic, publisher in publishers.items():
            message = sample(topic, i, nodes)
            publisher.publish(message)
            sent[topic].append(message)
    for publisher in publishers.values():     # the recorder has every message
        assert publisher.wait_for_all_acked(Duration(seconds=15))
        node.destroy_publisher(publisher)
    return sent


def first_difference(got, sent):
    """
    Index of the first message that differs (or is missing), None if all are equal.

    A cheap check where a full diff of hundreds of messages would take pytest minutes.
    """
    for i, (a, b) in enumerate(zip(got, sent)):
        if a != b:
            return i
    return None if len(got) == len(sent) else min(len(got), len(sent))


def stop(process, sig):
    process.send_signal(sig)
    try:
        output = process.communicate(timeout=15)[0]
        assert process.returncode == 0 and 'wrote' in output, output    # the bag closed
        return output
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGABRT)          # faulthandler prints every thread
        output = process.communicate(timeout=15)[0]
        pytest.fail(f'the recorder ignored {sig.name} for 15 s; its threads:\n{output}')
    finally:
        process.kill()


@pytest.mark.parametrize('sig', [signal.SIGINT, signal.SIGTERM])
def test_recorded_bag_gives_back_exactly_what_was_published(node, tmp_path, sig):
    recorder = start_recorder(tmp_path, 'exact')
    sent = publish_samples(node, 200)
    stop(recorder, sig)
    bag = tmp_path / 'exact'
    assert (bag / 'metadata.yaml').exists() and (bag / 'exact.mcap').exists()
    got = {topic: [] for topic in TOPICS}
    for topic, msgtype, _, data in read_messages(bag):
        got[topic].append(deserialize_message(data, TOPICS[topic]))
    for topic in TOPICS:                   # count, order and content, topic by topic
        assert first_difference(got[topic], sent[topic]) is None, topic
    decoded = [m for t, _, m in decode_messages(bag, ('/whip_state',))]   # rosbags' decoder
    assert [m.nodes[0].x for m in decoded] == [float(i) for i in range(200)]
    with open(bag / 'exact.mcap', 'rb') as stream:                      # mcap-ros2 decoder
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == 'ros2'
        schemas = {s.name: s.encoding for s in reader.get_summary().schemas.values()}
        assert schemas['whip_msgs/msg/WhipState'] == 'ros2msg'
        efforts = [list(m.effort) for _, c, _, m in reader.iter_decoded_messages()
                   if c.topic == '/torque_command']
    assert efforts == [[i * 0.5, -1.0, 0.0, 2.5] for i in range(200)]


def test_two_recorders_never_share_a_bag(node, tmp_path):
    first = start_recorder(tmp_path, 'shared')
    try:
        assert wait_until(lambda: (tmp_path / 'shared').exists(), 20.0)   # the bag is open
        second = start_recorder(tmp_path, 'shared')
        output = second.communicate(timeout=15)[0]
    except BaseException:
        first.kill()
        raise
    assert second.returncode != 0 and 'exists already' in output
    sent = publish_samples(node, 20)
    stop(first, signal.SIGINT)
    recorded = [deserialize_message(d, WhipState)
                for t, _, _, d in read_messages(tmp_path / 'shared') if t == '/whip_state']
    assert first_difference(recorded, sent['/whip_state']) is None


def test_replay_delivers_the_recorded_messages(node, tmp_path):
    recorder = start_recorder(tmp_path, 'to-replay')
    sent = publish_samples(node, 50)
    stop(recorder, signal.SIGINT)
    received = {topic: [] for topic in TOPICS}
    subscriptions = [node.create_subscription(kind, topic,
                                              lambda m, t=topic: received[t].append(m),
                                              QOS) for topic, kind in TOPICS.items()]
    run = subprocess.run(['whip', 'replay', str(tmp_path / 'to-replay'), '--rate', '5'],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
    wait_until(lambda: all(len(received[t]) >= len(sent[t]) for t in TOPICS), 10.0)
    for subscription in subscriptions:
        node.destroy_subscription(subscription)
    for topic in TOPICS:
        assert first_difference(received[topic], sent[topic]) is None, (topic, run.stderr)


# Last in this module: a killed recorder stays "matched" to publishers until its DDS lease
# runs out, which would make later tests publish before their recorder has subscribed.
def test_sigkill_leaves_the_written_chunks_readable(node, tmp_path):
    recorder = start_recorder(tmp_path, 'killed', topics=('/whip_state',))
    sent = publish_samples(node, 600, nodes=200,    # ~5 MiB: several chunks
                           topics=('/whip_state',))
    recorder.send_signal(signal.SIGKILL)
    recorder.wait(timeout=10)
    read, decoded, factory = [], [], DecoderFactory()
    schemas, channels = {}, {}
    with open(tmp_path / 'killed' / 'killed.mcap', 'rb') as stream:
        try:
            for record in StreamReader(stream).records:      # no summary: read what is there
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    channels[record.id] = record
                elif isinstance(record, Message):
                    channel = channels[record.channel_id]
                    decode = factory.decoder_for(channel.message_encoding,
                                                 schemas[channel.schema_id])
                    decoded.append(decode(record.data))
                    read.append(deserialize_message(record.data, WhipState))
        except EndOfFile:                  # the chunk being filled when the recorder died
            pass
    # Lost: at most the chunk being filled (rosbags closes a chunk past 1 MiB of records).
    record_size = len(serialize_message(sent['/whip_state'][0])) + 31
    per_chunk = -(-2**20 // record_size) + 1
    assert len(sent['/whip_state']) - per_chunk <= len(read) <= len(sent['/whip_state'])
    assert first_difference(read, sent['/whip_state'][:len(read)]) is None
    assert [m.nodes[1].y for m in decoded] == [1.0] * len(read)
