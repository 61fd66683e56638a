"""
whip_mocap: a motion capture stand-in, as a lab's driver publishes one.

Samples the plant's whip_state (a 1 kHz stream of plant time when `whip up --mocap`
starts it, of which the plant sends only the states the camera takes: its camera_rate) with
the model of capture.py and publishes what the cameras see on `mocap/markers`:
sensor_msgs/PointCloud2, one point per marker seen (fields x, y, z: float32, m, in the
whip_state's frame; id: uint32, the whip node the marker is on), stamped with the time of
the state it shows, delivered `latency_s` of wall time late, as drivers such as
motion_capture_tracking or vicon_stream publish markers. A throw (an episode: the plant's
time starts again) is seen with the settings as they were when it began.
"""
from collections import deque
import os
import threading
import time

import numpy as np
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import PointCloud2, PointField
from whip_common.inbox import all_finite, Drops
from whip_common.liveliness import announce
from whip_common.lockstep import DirectSubscription
from whip_common.node_main import run_node
from whip_common.parameters import (
    accept,
    check_declared,
    declare_all,
    names,
    refuse,
    Spec,
    values,
)
from whip_common.realtime import place_threads, set_scheduling
from whip_common.study import WHIP_NODES
from whip_common.timing import to_nanoseconds
from whip_msgs.msg import WhipState

from .capture import Capture, CaptureSettings, MotionCapture

TOPIC = 'mocap/markers'
POINT = np.dtype([('x', '<f4'), ('y', '<f4'), ('z', '<f4'), ('id', '<u4')])
FIELDS = [PointField(name='x', offset=0, datatype=PointField.FLOAT32, count=1),
          PointField(name='y', offset=4, datatype=PointField.FLOAT32, count=1),
          PointField(name='z', offset=8, datatype=PointField.FLOAT32, count=1),
          PointField(name='id', offset=12, datatype=PointField.UINT32, count=1)]
# Every frame of a throw kept until taken: 240 Hz for a 10 s episode, and the states it
# samples at 1 kHz.
QOS = QoSProfile(depth=10_000, history=HistoryPolicy.KEEP_LAST,
                 reliability=ReliabilityPolicy.RELIABLE)
DEFAULTS = CaptureSettings()
# s a wait for whip_state lasts, to notice stop(); the reader ends within a few of them
WAKE_EVERY = 0.05
THREADS_END_WITHIN = 5.0

PARAMETERS = (
    Spec('marker_nodes', list(DEFAULTS.marker_nodes), 'the whip nodes (1: at the hand, 25: '
         'the tip) that carry a marker; applies from the next throw'),
    Spec('rate', DEFAULTS.rate, "camera frames per second of plant time, of the plant's "
         'whip_state at 1 kHz (the plant sends only the states they take at its camera_rate, '
         'which whip up --mocap sets to this default); applies from the next throw',
         (1.0, 1000.0)),
    Spec('noise_m', DEFAULTS.noise_m, 'standard deviation of each coordinate (m); applies '
         'from the next throw', (0.0, 0.1)),
    Spec('latency_s', DEFAULTS.latency_s, 'wall time (s) a frame is delivered after the state '
         'it shows arrives; applies from the next throw', (0.0, 1.0)),
    Spec('dropout', DEFAULTS.dropout, 'chance that a marker is lost in a frame; applies from '
         'the next throw', (0.0, 0.99)),
    Spec('max_marker_speed', DEFAULTS.max_marker_speed, 'a marker faster than this (m/s) '
         'blurs and is lost; applies from the next throw', (0.01, 1000.0)),
    Spec('seed', DEFAULTS.seed, "the draws' seed (noise, dropouts); applies from the next "
         'throw', (1, 2**31 - 1)),
    Spec('cpu', -1, "the CPU the stand-in's threads run on (-1: the CPUs it started on); "
         "applies at once; whip up --realtime keeps it off the plant's CPU (what runs there "
         "between the plant's ticks slows the next tick's physics)", (-1, 1023)),
)


def settings_of(given: dict) -> CaptureSettings:
    """Return CaptureSettings from parameter values (checked: ValueError naming one)."""
    return CaptureSettings(marker_nodes=tuple(int(n) for n in given['marker_nodes']),
                           rate=given['rate'], noise_m=given['noise_m'],
                           latency_s=given['latency_s'], dropout=given['dropout'],
                           max_marker_speed=given['max_marker_speed'],
                           seed=given['seed']).check()


class MocapNode(Node):
    """
    whip_state in, the cameras' marker frames out, late by the latency.

    whip_state is read by take in a thread of its own, not by the executor's callbacks:
    at 1 kHz beside a real-time plant and controller on two cores, a callback's executor
    round (its wait set rebuilt for every message) cost the loop a share of its deadlines.
    """

    def __init__(self, **node_options):
        """Declare the parameters; subscribe to whip_state; start the reading and delivery."""
        super().__init__('whip_mocap', **node_options)
        declare_all(self, PARAMETERS)
        self.add_on_set_parameters_callback(self._check)
        check_declared(self, self._check)
        self._started_on = os.sched_getaffinity(0)
        self._place(self.get_parameter('cpu').value)
        self._publisher = self.create_publisher(PointCloud2, TOPIC, QOS)
        self._drops = Drops(lambda line: self.get_logger().warning(line))
        self._capture, self._last_ns = None, None
        self._due, self._ready = deque(), threading.Condition()
        self._stop = threading.Event()
        self._delivery = threading.Thread(target=self._deliver, name='delivery', daemon=True)
        self._delivery.start()
        self._states = DirectSubscription(self, WhipState, 'whip_state', QOS)
        self._reader = threading.Thread(target=self._read, name='reader', daemon=True)
        self._reader.start()
        self._alive = announce(self)

    def _check(self, parameters):
        given = values(self, names(PARAMETERS))
        given.update({p.name: p.value for p in parameters})
        try:
            settings_of(given)
        except ValueError as error:
            return refuse(str(error))
        cpu = next((p.value for p in parameters if p.name == 'cpu'), None)
        if cpu is not None and cpu != self.get_parameter('cpu').value:
            problem = self._place(cpu)
            if problem:
                return refuse(problem)
        return accept()

    def _place(self, cpu: int):
        """Run every thread on `cpu` (-1: the CPUs the process started on); a problem."""
        if cpu < 0:
            place_threads(self._started_on)
            return None
        problems = set_scheduling(0, cpu)
        for problem in problems:
            self.get_logger().warning(problem)
        return problems[0] if problems else None

    def _read(self) -> None:
        while not self._stop.is_set():
            self._states.wait(WAKE_EVERY)
            message = self._states.take_now()
            while message is not None and not self._stop.is_set():
                self._on_state(message)
                message = self._states.take_now()

    def _on_state(self, message) -> None:
        stamp = to_nanoseconds(message.header.stamp)
        state = [(p.x, p.y, p.z) for p in message.nodes]
        if len(state) != WHIP_NODES or not all_finite(v for p in state for v in p):
            self._drops.drop(('malformed whip_state', f'{len(state)} nodes, or one not finite'))
            return
        if self._capture is None or stamp <= self._last_ns:      # a new throw
            camera = MotionCapture(settings_of(values(self, names(PARAMETERS))))
            self._capture = Capture(camera)
        self._last_ns = stamp
        capture, unseen = self._capture, self._capture.unseen
        latency = capture.camera.settings.latency_s
        frames = capture.add(stamp, state)
        if capture.unseen and not unseen:           # said once a throw
            self.get_logger().warning(
                f'whip_state is sparser than the camera at {capture.camera.settings.rate:g} '
                "Hz: frames are missing; set the plant's camera_rate to this rate, or 0")
        for frame_stamp, positions in frames:
            cloud = self._cloud(message.header.frame_id, frame_stamp, positions)
            with self._ready:
                self._due.append((time.monotonic() + latency, cloud))
                self._ready.notify()

    def _cloud(self, frame_id: str, stamp_ns: int, positions) -> PointCloud2:
        seen = ~np.isnan(positions[:, 0])
        points = np.zeros(int(seen.sum()), POINT)
        for axis, name in enumerate('xyz'):
            points[name] = positions[seen, axis]
        points['id'] = np.asarray(self._capture.camera.settings.marker_nodes)[seen]
        cloud = PointCloud2(height=1, width=len(points), fields=FIELDS, is_bigendian=False,
                            point_step=POINT.itemsize, row_step=POINT.itemsize * len(points),
                            is_dense=True, data=points.tobytes())
        cloud.header.frame_id = frame_id
        cloud.header.stamp.sec, cloud.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        return cloud

    def _deliver(self) -> None:
        while not self._stop.is_set():
            with self._ready:
                while not self._due and not self._stop.is_set():
                    self._ready.wait(0.1)
                if self._stop.is_set():
                    return
                due, cloud = self._due[0]
                wait = due - time.monotonic()
                if wait > 0:
                    self._ready.wait(wait)
                    continue
                self._due.popleft()
            self._publisher.publish(cloud)

    def stop(self) -> None:
        """End the reading and delivery (frames still due are dropped); once."""
        if self._stop.is_set():
            return
        self._stop.set()
        with self._ready:
            self._ready.notify()
        self._delivery.join(timeout=1.0)
        self._reader.join(timeout=THREADS_END_WITHIN)
        self._states.destroy()

    def destroy_node(self):
        """Stop first: a reader waiting on the subscription as it is destroyed crashes."""
        self.stop()
        return super().destroy_node()


def main(args=None):
    """Run the motion capture stand-in until Ctrl-C or SIGTERM."""
    return run_node(MocapNode, args)
