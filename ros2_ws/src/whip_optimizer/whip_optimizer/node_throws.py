"""
Throws on the plant node, seen as a robot sees them: the plant's whip_state, or a mocap.

`NodeThrows.throw(movement, xyz)` returns (EpisodeResult, frames) like the in-process
SimulatedPlant's. Where a motion capture is up (a node publishes `mocap/markers`, the
stand-in whip_mocap or a lab's driver) the frames are its markers (MarkerFrames), with the
settings read from its parameters; else the plant's whip_state (Frames). Where the plant
runs on the wall clock (its realtime_factor > 0: `whip up --realtime`) the throws do too;
a throw its real-time guard stops raises GuardTripped carrying what was seen of it.
"""
import threading
import time

import numpy as np
from rcl_interfaces.srv import GetParameters
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.parameter import parameter_value_to_python
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import PointCloud2
from whip_common.episodes import EpisodeFailed, GuardTripped
from whip_common.inbox import all_finite, Drops
from whip_common.lockstep import wait_until
from whip_common.services import call, heard_by_writers, resolve, ServiceFailed
from whip_common.study import TIMESTEP, WHIP_NODES
from whip_common.timing import TickSchedule, to_nanoseconds
from whip_mocap.capture import CaptureSettings, FEED_RATE, frame_stamps, MarkerFrames
from whip_msgs.msg import WhipState
from whip_strike.simulator import Frames

from .node_episodes import NodeEpisodes

MOCAP = 'whip_mocap'
MOCAP_TOPIC = 'mocap/markers'
FRAMES_TIMEOUT = 10.0         # s after an episode's result for its last frame
FIRST_FRAME_TIMEOUT = 1.0     # s after it with no frame at all: the plant's whip_state is off
MATCH_TIMEOUT = 10.0          # s for a new subscription to match its publisher
DISCOVERY_S = 2.0             # s to look for a motion capture in the graph
# Frames kept while a throw runs: every frame of a 10 s episode at 1 kHz, none dropped.
FRAMES_QOS = QoSProfile(depth=10_000, history=HistoryPolicy.KEEP_LAST,
                        reliability=ReliabilityPolicy.RELIABLE)
POINT = np.dtype([('x', '<f4'), ('y', '<f4'), ('z', '<f4'), ('id', '<u4')])
# The largest whip_state taken as a frame (its CDR): a whip of WHIP_NODES nodes is well
# under a kilobyte; a peer's frame of 80,000 nodes (1.9 MB) is refused by its size alone.
MAX_FRAME_BYTES = 64 * 1024


class NodeThrows:
    """The plant node's throws and what its sensing saw of them (see the module)."""

    backend = 'nodes'

    def __init__(self, episodes: NodeEpisodes):
        """
        Throw through `episodes` (a pair's, on the plant's own clock), watching its sensing.

        The episode duration is the plant's, read now, as is whether it keeps the wall clock.
        """
        self._episodes = episodes
        node, namespace = episodes.node, episodes.namespace
        self.duration = episodes.duration or episodes.plant_parameter('episode_duration')
        self.clock = 'wall' if self._episodes.plant_parameter('realtime_factor') > 0 \
            else 'lockstep'
        self.drops = Drops(lambda line: node.get_logger().warning(line))
        self._frames, self._lock = {}, threading.Lock()
        self._arrived = threading.Condition(self._lock)
        self.mocap = self._mocap_settings(node, namespace)
        self.sensing = 'whip_state' if self.mocap is None else 'mocap'
        name = MOCAP_TOPIC if self.mocap else 'whip_state'
        topic = resolve(name, namespace) if namespace else name
        # One frame at a time, in the order they came: under the optimiser's threads a
        # later frame kept before an earlier one ended the wait for the last with one missing.
        self._subscription = node.create_subscription(
            PointCloud2 if self.mocap else WhipState, topic,
            self._on_markers if self.mocap else self._on_state, FRAMES_QOS,
            callback_group=MutuallyExclusiveCallbackGroup(), raw=not self.mocap)
        # Matched, both ways, before the first throw, or its first frames go unseen (a
        # clean-clone run lost some and fitted another whip).
        if not wait_until(lambda: self._subscription.get_publisher_count() > 0, MATCH_TIMEOUT):
            self.destroy()
            raise EpisodeFailed(f'no node publishes {topic} (the throws would go unseen)')
        heard_by_writers(node, [self._subscription.topic_name], MATCH_TIMEOUT)

    @property
    def control_period(self) -> float:
        """Return the control period the throws run at."""
        return self._episodes.control_period

    def destroy(self) -> None:
        """Stop watching."""
        self._episodes.node.destroy_subscription(self._subscription)

    def throw(self, movement, xyz):
        """
        One throw: the plant's result and the frames seen of it.

        EpisodeFailed if another node writes the frames' topic (they could be forged);
        frames that are malformed are dropped and counted (`drops`).
        """
        with self._lock:
            self._frames.clear()
        try:
            result = self._episodes.run(movement, xyz)
        except GuardTripped as tripped:
            tripped.frames = self._seen(tripped.result.end_time, wait_s=0.0)
            raise
        self._check_writers()
        return result, self._seen(result.end_time, wait_s=FRAMES_TIMEOUT)

    def _seen(self, end_time: float, wait_s: float):
        """Return the frames up to a throw's end, waiting up to `wait_s` for the last."""
        end_ns = round(end_time * 1e9)
        final = self._last_frame_ns(end_ns)
        now = time.monotonic()
        first, last = now + min(FIRST_FRAME_TIMEOUT, wait_s), now + wait_s
        with self._lock:
            while final not in self._frames and time.monotonic() < last:
                if not self._frames and time.monotonic() > first:
                    break           # no frames come (the plant's whip_state is off)
                self._arrived.wait(0.05)
            stamps = sorted(s for s in self._frames if s <= end_ns)
            rows = [self._frames[s] for s in stamps]
        if self.mocap is not None:
            shape = (len(stamps), len(self.mocap.marker_nodes), 3)
            return MarkerFrames(tuple(stamps), tuple(self.mocap.marker_nodes),
                                np.asarray(rows, float).reshape(shape))
        if wait_s and stamps and stamps[-1] != end_ns:
            raise EpisodeFailed(f'whip_state frames of the throw ended at {stamps[-1]} ns, '
                                f"not at the episode's end ({end_ns} ns)")
        _check_spacing(stamps)
        shape = (len(stamps), len(rows[0]) if rows else 0, 3)
        return Frames(tuple(stamps), np.asarray(rows, float).reshape(shape))

    def _last_frame_ns(self, end_ns: int) -> int:
        """
        Return the stamp of a throw's last frame: its end, or the stand-in camera's last.

        The stand-in takes its frames from the plant's whip_state at FEED_RATE (every few
        ticks and the last); a lab's camera would not, and its wait ends at its timeout.
        """
        if self.mocap is None:
            return end_ns
        schedule = TickSchedule.for_episode(self.duration, self.control_period, TIMESTEP)
        every = schedule.ticks_per(FEED_RATE)
        ticks = next(k for k in range(schedule.count) if schedule.end_stamp_ns(k) >= end_ns) + 1
        states = [schedule.end_stamp_ns(k) for k in range(ticks)
                  if schedule.view_due(k, every, ticks)]
        return frame_stamps(states, self.mocap.rate)[-1]

    def _check_writers(self) -> None:
        if self._subscription.get_publisher_count() <= 1:
            return
        node = self._episodes.node
        writers = sorted({f'{i.node_namespace.rstrip("/")}/{i.node_name}' for i in
                          node.get_publishers_info_by_topic(self._subscription.topic_name)})
        if len(writers) > 1:
            raise EpisodeFailed(f'more than one node writes {self._subscription.topic_name} '
                                f'({", ".join(writers)}): its frames could be forged')

    def _on_state(self, data: bytes) -> None:
        if len(data) > MAX_FRAME_BYTES:           # never made into 80,000 Python points
            self.drops.drop(('malformed frame', f'{len(data)} bytes, more than a whip of '
                             f'{WHIP_NODES} nodes'))
            return
        message = deserialize_message(data, WhipState)
        nodes = [(p.x, p.y, p.z) for p in message.nodes] if len(message.nodes) == WHIP_NODES \
            else ()
        if not nodes or not all_finite(v for n in nodes for v in n):
            self.drops.drop(('malformed frame', f'{len(message.nodes)} nodes, or one not '
                             'finite'))
            return
        self._keep(to_nanoseconds(message.header.stamp), nodes)

    def _on_markers(self, message) -> None:
        markers = list(self.mocap.marker_nodes)
        if message.point_step != POINT.itemsize or len(message.data) != \
                message.point_step * message.width * max(message.height, 1):
            self.drops.drop(('malformed markers', 'not x, y, z, id points'))
            return
        if message.width * max(message.height, 1) > len(markers):
            self.drops.drop(('malformed markers', 'more points than markers'))
            return
        points = np.frombuffer(bytes(message.data), POINT)
        row = np.full((len(markers), 3), np.nan)
        for point in points:
            if int(point['id']) not in markers:
                self.drops.drop(('malformed markers', f'an unknown marker id {point["id"]}'))
                return
            row[markers.index(int(point['id']))] = [point['x'], point['y'], point['z']]
        if not np.isfinite(row[~np.isnan(row[:, 0])]).all():
            self.drops.drop(('malformed markers', 'a position not finite'))
            return
        self._keep(to_nanoseconds(message.header.stamp), row)

    def _keep(self, stamp_ns: int, row) -> None:
        with self._lock:
            self._frames[stamp_ns] = row
            self._arrived.notify_all()

    @staticmethod
    def _mocap_settings(node, namespace: str):
        """Return the motion capture's settings where one publishes markers, else None."""
        topic = resolve(MOCAP_TOPIC, namespace) if namespace else node.resolve_topic_name(
            MOCAP_TOPIC)
        if not wait_until(lambda: node.count_publishers(topic) > 0, DISCOVERY_S):
            return None
        name = resolve(MOCAP, namespace) if namespace else MOCAP
        client = node.create_client(GetParameters, f'{name}/get_parameters')
        fields = ('marker_nodes', 'rate', 'noise_m', 'latency_s', 'dropout',
                  'max_marker_speed', 'seed')
        try:
            answer = call(client, GetParameters.Request(names=list(fields)), 10.0, 1.0)
        except ServiceFailed as error:
            raise EpisodeFailed(f'{topic} is published, but {name} does not answer for its '
                                f'settings ({error})') from None
        finally:
            node.destroy_client(client)
        given = dict(zip(fields, (parameter_value_to_python(v) for v in answer.values)))
        given['marker_nodes'] = tuple(int(n) for n in given['marker_nodes'])
        return CaptureSettings(**given).check()


def _check_spacing(stamps) -> None:
    """Raise EpisodeFailed if frames are missing: all but the last are evenly spaced."""
    gaps = {b - a for a, b in zip(stamps[:-1], stamps[1:-1])}
    if len(gaps) > 1:
        raise EpisodeFailed(f'whip_state frames were lost during the throw (gaps of '
                            f'{sorted(gaps)} ns)')
