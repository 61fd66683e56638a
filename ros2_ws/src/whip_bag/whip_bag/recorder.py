"""
Record topics of a running system into a rosbag2 bag, from the raw CDR rclpy takes.

A thread takes every queued message of its subscriptions through one wait set (outside
the executor, so a lockstep run at 10 kHz is recorded without loss) and writes it with
its receive time, as `ros2 bag record` does: wall time, or with `use_sim_time` (as
`ros2 bag record --use-sim-time`) the simulation time of the latest /clock message. Each
episode starts its simulation time at 0 again; so that log time never runs backwards in a
bag of several episodes, a /clock that jumps back continues from where the last one ended.
"""
import importlib
import threading
import time

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from whip_common.lockstep import DirectSubscriptions, wait_until
from whip_common.services import heard_by_writers
from whip_common.timing import to_nanoseconds

from .bag import BagWriter, SYSTEM_TOPICS

CLOCK_TOPIC, CLOCK_TYPE = '/clock', 'rosgraph_msgs/msg/Clock'
RECORD_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                        reliability=ReliabilityPolicy.RELIABLE)


def message_class(msgtype: str):
    """Return the rclpy message class of 'pkg/msg/Type'."""
    package, _, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


class SimulationClock:
    """Log time from /clock messages, continued across the resets between episodes."""

    def __init__(self):
        """No clock seen yet: time 0."""
        self._offset = 0          # ns added to the clock since its last jump back
        self._last = 0            # the latest /clock value (ns)
        self.now_ns = 0

    def tick(self, data: bytes) -> None:
        """Advance to the time of a raw /clock message."""
        stamp_ns = to_nanoseconds(deserialize_message(data, Clock).clock)
        if stamp_ns < self._last:                 # a new episode: continue, never go back
            self._offset += self._last
        self._last = stamp_ns
        self.now_ns = self._offset + stamp_ns


class Recorder:
    """Records `topics` ({name: type}) of `node`'s graph into a new bag at `path`."""

    def __init__(self, node, path, topics: dict = None, use_sim_time: bool = None):
        """Start recording; `use_sim_time` defaults to the node's parameter."""
        self._node = node
        self.topics = dict(topics or SYSTEM_TOPICS)
        self.writer = BagWriter(path, self.topics)
        self.path = self.writer.path
        if use_sim_time is None:
            use_sim_time = node.get_parameter('use_sim_time').value
        self._clock = SimulationClock() if use_sim_time else None
        subscribed = dict(self.topics)
        if self._clock is not None:
            subscribed.setdefault(CLOCK_TOPIC, CLOCK_TYPE)    # for the time, recorded or not
        # /clock first: each batch's messages take the time of the clock before them.
        order = sorted(subscribed, key=lambda topic: topic != CLOCK_TOPIC)
        self._subscriptions = DirectSubscriptions(
            node, [(topic, message_class(subscribed[topic])) for topic in order], RECORD_QOS,
            raw=True)
        self.counts = dict.fromkeys(self.topics, 0)      # messages recorded per topic
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._record, daemon=True)
        self._thread.start()

    def wait_for_publishers(self, topics, timeout_s: float = 5.0) -> bool:
        """
        Wait until the subscriptions of `topics` have matched a publisher each, both ways.

        Then a recording started just before a run misses none of its first messages. The
        node must be spun in another thread (the writers' nodes are asked).
        """
        wanted = [sub for topic, sub in zip(self._subscriptions.topics,
                                            self._subscriptions.subscriptions)
                  if topic in topics]
        if not wait_until(lambda: all(sub.get_publisher_count() > 0 for sub in wanted),
                          timeout_s):
            return False
        heard_by_writers(self._node, [sub.topic_name for sub in wanted], timeout_s)
        return True

    def wait_for_counts(self, counts: dict, timeout_s: float = 5.0) -> bool:
        """Wait until at least counts[topic] messages of each topic are recorded."""
        return wait_until(lambda: all(self.counts.get(topic, 0) >= count
                                      for topic, count in counts.items()), timeout_s,
                          poll_s=0.005)

    def _take_all(self) -> int:
        return self._subscriptions.take_all(self._write)

    def _write(self, index: int, data: bytes) -> None:
        topic = self._subscriptions.topics[index]
        clock = self._clock
        if clock is not None and topic == CLOCK_TOPIC:
            clock.tick(data)
            if topic not in self.topics:
                return
        self.writer.write(topic, clock.now_ns if clock else time.time_ns(), data)
        self.counts[topic] += 1

    def _record(self):
        while not self._stop.is_set():
            self._subscriptions.wait(0.05)            # 50 ms, to notice stop()
            self._take_all()

    def stop(self) -> int:
        """Record what is still queued, close the bag; returns the message count."""
        self._stop.set()
        self._thread.join(timeout=5.0)
        self._take_all()
        self.writer.close()
        self._subscriptions.destroy()
        return self.writer.count
