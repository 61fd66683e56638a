"""rosbag2 bags (metadata.yaml + MCAP, profile ros2, CDR, ros2msg schemas) via `rosbags`.

Messages arrive as the CDR bytes rclpy gives; this module never encodes them itself. The
whip_msgs definitions are read from the installed package, so the schemas embedded in a
bag let any reader (ros2 bag, Foxglove, rosbags, mcap-ros2) decode the custom types.
"""
import re
import time
from pathlib import Path

from ament_index_python.packages import get_package_share_directory
from rosbags.interfaces import (Qos, QosDurability, QosHistory, QosLiveliness, QosReliability,
                                QosTime)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

# The system's topics and their types: what a recorder records by default.
SYSTEM_TOPICS = {
    '/joint_states': 'sensor_msgs/msg/JointState',
    '/torque_command': 'whip_msgs/msg/TorqueCommand',
    '/whip_state': 'whip_msgs/msg/WhipState',
    '/whip_markers': 'visualization_msgs/msg/MarkerArray',
    '/clock': 'rosgraph_msgs/msg/Clock',
    '/optimise/progress': 'whip_msgs/msg/OptimiseProgress',
}
BAG_NAME = re.compile(r'^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$')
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
    """A new bag's path inside `directory`; a name may not leave it or reuse a bag."""
    name = name or f'whip-{time.strftime("%Y%m%d-%H%M%S")}-{time.time_ns() % 10**6:06d}'
    if not BAG_NAME.match(name):
        raise ValueError(f'bag name {name!r}: use letters, digits, ".", "_" and "-" only '
                         '(a name, not a path)')
    path = Path(directory) / name
    if path.exists():
        raise ValueError(f'bag {path} exists already; choose another name')
    return path


class BagWriter:
    """Writes raw CDR messages into a new rosbag2 bag.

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


def read_messages(path, topics=None):
    """(topic, msgtype, log time ns, CDR bytes) of a bag, in log-time order."""
    with Reader(Path(path)) as reader:
        connections = [c for c in reader.connections if topics is None or c.topic in topics]
        for connection, timestamp, data in reader.messages(connections=connections):
            yield connection.topic, connection.msgtype, timestamp, bytes(data)


def decode_messages(path, topics=None):
    """(topic, log time ns, message) with rosbags' own CDR decoder and our typestore."""
    store = typestore()
    for topic, msgtype, timestamp, data in read_messages(path, topics):
        yield topic, timestamp, store.deserialize_cdr(data, msgtype)
