"""
rosbag2 bags (metadata.yaml + MCAP, profile ros2, CDR, ros2msg schemas) via `rosbags`.

Messages arrive as the CDR bytes rclpy gives; this module never encodes them itself. The
whip_msgs definitions are read from the installed package, so the schemas embedded in a
bag let any reader (ros2 bag, Foxglove, rosbags, mcap-ros2) decode the custom types.
"""
from pathlib import Path
import struct
import time

from ament_index_python.packages import get_package_share_directory
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import get_types_from_msg, get_typestore, Stores
from whip_common.output import check_name, open_file, refuse_link

# The system's topics and their types: what a recorder records by default.
SYSTEM_TOPICS = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/torque_command': 'whip_msgs/msg/TorqueCommand',
    '/whip_state': 'whip_msgs/msg/WhipState',
    '/whip_markers': 'visualization_msgs/msg/MarkerArray',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/optimise/progress': 'whip_msgs/msg/OptimiseProgress',
}
_NO_TIME = QosTime(0, 0)
RELIABLE_QOS = Qos(QosHistory.KEEP_LAST, 10, QosReliability.RELIABLE, QosDurability.VOLATILE,
                   _NO_TIME, _NO_TIME, QosLiveliness.AUTOMATIC, _NO_TIME, False)


def typestore():
    """ROS 2 Jazzy's standard types plus whip_msgs, from its installed .msg files."""
    store = get_typestore(Stores.ROS2_JAZZY)
    msg_dir = Path(get_package_share_directory('whip_msgs')) / 'msg'
    types = {}
    for path in sorted(msg_dir.glob('*.msg')):
        types.update(get_types_from_msg(path.read_text(), f'whip_msgs/msg/{path.stem}'))
    store.register(types)
    return store


def bag_path(directory, name: str = None) -> Path:
    """Return a new bag's path inside `directory`; a name may not leave it or reuse a bag."""
    name = name or f'whip-{time.strftime("%Y%m%d-%H%M%S")}-{time.time_ns() % 10**6:06d}'
    check_name(name, 'bag name')
    path = Path(directory) / name
    refuse_link(path, 'bag')
    if path.exists():
        raise ValueError(f'bag {path} exists already; choose another name')
    return path


class BagWriter:
    """
    Writes raw CDR messages into a new rosbag2 bag.

    A finished MCAP chunk is flushed to the file at once, so a crash loses only the chunk
    being filled.
    """

    def __init__(self, path, topics: dict, store=None):
        store = store or typestore()
        self.path = Path(path)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()                      # refuses an existing path: never shared
        self._connections = {
            topic: self._writer.add_connection(topic, msgtype, typestore=store,
                                               offered_qos_profiles=[RELIABLE_QOS])
            for topic, msgtype in topics.items()}
        self._chunks_written = 0
        self.count = 0

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        self._writer.write(self._connections[topic], timestamp_ns, data)
        self.count += 1
        storage = self._writer.storage
        if len(storage.chunks) != self._chunks_written:
            self._chunks_written = len(storage.chunks)
            storage.bio.flush()

    def close(self) -> None:
        self._writer.close()


class BagError(ValueError):
    """A path that is not a readable bag, with what to do about it."""


def check_bag(path) -> Path:
    """
    Return the path of a complete bag.

    FileNotFoundError if there is nothing at `path`, else BagError saying what is wrong
    (and how to repair it).
    """
    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f'{path}: no such bag (a bag is a directory with '
                                'metadata.yaml)')
    if not path.is_dir():
        raise BagError(f'{path} is not a bag directory (a bag is a directory with '
                       'metadata.yaml and an .mcap file)')
    recordings = sorted(path.glob('*.mcap'))
    if not (path / 'metadata.yaml').exists():
        if recordings:
            raise BagError(f'{path} has no metadata.yaml: its recorder was killed? '
                           f'`whip bag repair {path}` recovers its messages into a new bag')
        raise BagError(f'{path} is not a bag: no metadata.yaml and no .mcap file')
    try:
        with Reader(path):
            pass
    except Exception as error:               # rosbags' own errors say what is broken
        raise BagError(f'{path} cannot be read ({error}): if it is a killed recording, '
                       f'`whip bag repair {path}` recovers its messages') from None
    return path


def repair_bag(path, out=None) -> tuple:
    """
    Rewrite the readable messages of a damaged bag into a new complete one.

    Reads the MCAP file record by record up to where it is cut off (the chunk a killed
    recorder was filling), and writes every message read, with its log time and topic,
    into a new bag at `out` (default: PATH-repaired). Returns (new bag path, messages).
    """
    path = Path(path)
    recordings = sorted(path.glob('*.mcap')) if path.is_dir() else []
    if not recordings:
        raise BagError(f'{path}: no .mcap file to repair')
    out = Path(out) if out else path.with_name(path.name + '-repaired')
    if out.exists():
        raise BagError(f'{out} exists already; choose another output (--out)')
    schemas, channels, messages = {}, {}, []
    with open_file(recordings[0], 'rb') as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record.name
                elif isinstance(record, Channel):
                    channels[record.id] = (record.topic, record.schema_id)
                elif isinstance(record, Message):
                    messages.append((record.channel_id, record.log_time, bytes(record.data)))
        except (EndOfFile, McapError, struct.error, ValueError):
            pass                       # the cut-off end: everything before it is kept
    topics = {topic: schemas[schema] for topic, schema in channels.values()}
    writer = BagWriter(out, topics)
    try:
        for channel, log_time, data in messages:
            writer.write(channels[channel][0], log_time, data)
    finally:
        writer.close()
    return out, len(messages)


def bag_topics(path) -> list:
    """(topic, msgtype) of every connection of a bag."""
    with Reader(check_bag(path)) as reader:
        return [(c.topic, c.msgtype) for c in reader.connections]


def read_messages(path, topics=None):
    """(topic, msgtype, log time ns, CDR bytes) of a bag, in log-time order."""
    with Reader(check_bag(path)) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        if not connections:               # rosbags reads every connection for an empty list
            return
        for connection, timestamp, data in reader.messages(connections=connections):
            yield connection.topic, connection.msgtype, timestamp, bytes(data)


def decode_messages(path, topics=None):
    """(topic, log time ns, message) with rosbags' own CDR decoder and our typestore."""
    store = typestore()
    for topic, msgtype, timestamp, data in read_messages(path, topics):
        yield topic, timestamp, store.deserialize_cdr(data, msgtype)


def bag_info(path) -> str:
    """Return what `ros2 bag info` prints of a bag (BagError for one that cannot be read)."""
    import datetime
    with Reader(check_bag(path)) as reader:
        files = sorted(p.name for p in Path(path).glob('*.mcap'))
        size = sum(p.stat().st_size for p in Path(path).iterdir() if p.is_file())
        start, end = reader.start_time, reader.end_time
        width = max((len(c.topic) for c in reader.connections), default=0)
        topics = [f'Topic: {c.topic:<{width}} | Type: {c.msgtype} | Count: {c.msgcount} | '
                  f'Serialization Format: cdr' for c in reader.connections]

        def when(ns):
            moment = datetime.datetime.fromtimestamp(ns / 1e9, datetime.timezone.utc)
            return f'{moment:%b %d %Y %H:%M:%S}.{ns % 10**9:09d} ({ns / 1e9:.9f})'
        lines = [f'Files:             {files[0] if files else "-"}',
                 *(f'                   {name}' for name in files[1:]),
                 f'Bag size:          {size / 1024:.1f} KiB',
                 'Storage id:        mcap',
                 f'Duration:          {(end - start) / 1e9:.9f}s',
                 f'Start:             {when(start)}',
                 f'End:               {when(end)}',
                 f'Messages:          {reader.message_count}',
                 f'Topic information: {topics[0] if topics else ""}',
                 *(f'                   {line}' for line in topics[1:])]
    return '\n'.join(lines)
