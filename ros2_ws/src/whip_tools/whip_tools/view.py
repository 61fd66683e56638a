"""
A live view for the Foxglove app: the system's topics relayed to a Foxglove WebSocket server.

Every message of the plant's markers, joint states, whip state, /clock and the
optimisation progress is taken as the CDR bytes rclpy receives and logged, untouched, to a
foxglove-sdk channel of the same topic with its ROS 2 schema (ros2msg), so the app decodes
it as it would a ROS bag. docs/foxglove/whip-layout.json has a layout (3D scene, joint
angles, L* over evaluations).
"""
import threading

import foxglove
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from whip_bag.bag import SYSTEM_TOPICS, typestore
from whip_bag.recorder import message_class
from whip_common.lockstep import DirectSubscriptions

VIEW_TOPICS = ('/whip_markers', '/joint_states', '/whip_state', '/clock', '/optimise/progress')
VIEW_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100,
                      reliability=ReliabilityPolicy.RELIABLE)
DEFAULT_PORT = 8765


class LiveView:
    """Relays `topics` of `node`'s graph to a Foxglove WebSocket server until stop()."""

    def __init__(self, node, host: str = '127.0.0.1', port: int = DEFAULT_PORT,
                 topics=VIEW_TOPICS):
        """Start the server and the relay thread."""
        store = typestore()
        self.server = foxglove.start_server(name='whip', host=host, port=port)
        self.port = self.server.port
        self._channels = []
        for topic in topics:
            msgtype = SYSTEM_TOPICS[topic]
            definition, _ = store.generate_msgdef(msgtype, ros_version=2)
            schema = foxglove.Schema(name=msgtype, encoding='ros2msg',
                                     data=definition.encode())
            self._channels.append(foxglove.Channel(topic, schema=schema,
                                                   message_encoding='cdr'))
        self._subscriptions = DirectSubscriptions(
            node, [(topic, message_class(SYSTEM_TOPICS[topic])) for topic in topics], VIEW_QOS,
            raw=True)
        self._stop = threading.Event()
        self.relayed = 0
        self._thread = threading.Thread(target=self._relay, daemon=True)
        self._thread.start()

    def _relay(self):
        while not self._stop.is_set():
            self._subscriptions.wait(0.05)           # 50 ms, to notice stop()
            self.relayed += self._subscriptions.take_all(
                lambda index, data: self._channels[index].log(data))

    def stop(self) -> None:
        """Stop relaying, close the server and the subscriptions."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        self._subscriptions.destroy()
        for channel in self._channels:
            channel.close()
        self.server.stop()
