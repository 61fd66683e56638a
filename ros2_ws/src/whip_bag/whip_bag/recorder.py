"""Record topics of a running system into a rosbag2 bag, from the raw CDR rclpy takes.

A thread takes every queued message of its subscriptions through one wait set (outside
the executor, so a lockstep run at 10 kHz is recorded without loss) and writes it with
its receive time, as `ros2 bag record` does.
"""
import importlib
import threading
import time

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from whip_common.lockstep import NeverExecuted, wait_until

from .bag import SYSTEM_TOPICS, BagWriter

RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE)


def message_class(msgtype: str):
    """The rclpy message class of 'pkg/msg/Type'."""
    package, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


class Recorder:
    def __init__(self, node, path, topics: dict = None):
        self.topics = dict(topics or SYSTEM_TOPICS)
        self.writer = BagWriter(path, self.topics)
        self.path = self.writer.path
        group = NeverExecuted()
        self._subscriptions = [
            (topic, node.create_subscription(message_class(msgtype), topic, lambda _: None,
                                             RECORD_QOS, callback_group=group, raw=True))
            for topic, msgtype in self.topics.items()]
        self._node = node
        self._wait_set = _rclpy.WaitSet(len(self._subscriptions), 0, 0, 0, 0, 0,
                                        node.context.handle)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._record, daemon=True)
        self._thread.start()

    def wait_for_publishers(self, topics, timeout_s: float = 5.0) -> bool:
        """Wait until the subscriptions of `topics` have matched a publisher each.

        Then a recording started just before a run misses none of its first messages.
        """
        wanted = [sub for topic, sub in self._subscriptions if topic in topics]
        return wait_until(lambda: all(sub.get_publisher_count() > 0 for sub in wanted),
                          timeout_s)

    def _take_all(self) -> int:
        taken = 0
        for topic, subscription in self._subscriptions:
            while True:
                message = subscription.handle.take_message(subscription.msg_type, True)
                if message is None:
                    break
                self.writer.write(topic, time.time_ns(), message[0])
                taken += 1
        return taken

    def _record(self):
        wait_set = self._wait_set
        while not self._stop.is_set():
            wait_set.clear_entities()
            for _, subscription in self._subscriptions:
                wait_set.add_subscription(subscription.handle)
            wait_set.wait(50_000_000)            # 50 ms, to notice stop()
            self._take_all()

    def stop(self) -> int:
        """Record what is still queued, close the bag; returns the message count."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        self._take_all()
        self.writer.close()
        for _, subscription in self._subscriptions:
            self._node.destroy_subscription(subscription)
        return self.writer.count
