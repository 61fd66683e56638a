"""
A lab's motion capture, modelled: a few markers on the whip, seen at a camera's rate.

What a system such as Vicon, OptiTrack or Qualisys gives through its ROS driver, as
PointCloud2 frames of marker positions, rather than the simulator's state:

- markers on chosen whip nodes (`marker_nodes`, 1 the node at the hand, 25 the tip);
- frames at `rate` of plant time: each shows the whip at the first state at or after the
  frame's instant (whip_common.timing.Shutter) of a 1 kHz stream (the plant's whip_state,
  which then sends only those states: its `camera_rate`; or the in-process plant's at the
  same ticks), stamped with that state's time;
- Gaussian noise of `noise_m` per coordinate, positions rounded to float32 (the
  PointCloud2's x, y, z);
- each marker lost in a frame with probability `dropout`, and whenever it moved faster
  than `max_marker_speed` since the frame before (motion blur: a whip's tip passes
  20 m/s, 8 cm between two frames at 240 Hz);
- frames delivered `latency_s` of wall time late (the node's doing; a frame's stamp and
  content do not depend on it).

The draws are seeded: a throw's come from `seed` and the whip as its first frame shows
it, so that the plant node seen through the mocap node and the in-process plant seen
through this model give the same frames for the same throw (the simulation is the same
to the bit in lockstep). Frames are MarkerFrames: stamps, the marker nodes, positions
with NaN for a marker not seen.
"""
from dataclasses import dataclass
import zlib

import numpy as np
from whip_common.timing import Shutter

WHIP_NODES = 25
DEFAULT_MARKERS = (1, 5, 9, 13, 17, 21, 25)   # the hand, every fourth node, the tip
DEFAULT_RATE = 240.0         # Hz: a common camera rate
DEFAULT_NOISE = 0.001        # m per coordinate (0.5-1 mm of a calibrated system)
DEFAULT_LATENCY = 0.005      # s
DEFAULT_DROPOUT = 0.02       # per marker and frame
DEFAULT_MAX_SPEED = 15.0     # m/s: faster markers blur and are lost
FEED_RATE = 1000.0           # Hz of plant time: the whip_state the model samples


@dataclass(frozen=True)
class CaptureSettings:
    """The motion capture's settings (the mocap node's parameters)."""

    marker_nodes: tuple = DEFAULT_MARKERS
    rate: float = DEFAULT_RATE
    noise_m: float = DEFAULT_NOISE
    latency_s: float = DEFAULT_LATENCY
    dropout: float = DEFAULT_DROPOUT
    max_marker_speed: float = DEFAULT_MAX_SPEED
    seed: int = 1

    def check(self) -> 'CaptureSettings':
        """Return self, or ValueError naming the setting that is wrong."""
        nodes = list(self.marker_nodes)
        if not nodes or len(set(nodes)) != len(nodes) or not all(
                1 <= n <= WHIP_NODES for n in nodes):
            raise ValueError(f'marker_nodes must be distinct whip nodes 1..{WHIP_NODES}, '
                             f'got {nodes}')
        if not 1.0 <= self.rate <= FEED_RATE:
            raise ValueError(f'rate must be in 1..{FEED_RATE:g} Hz, got {self.rate}')
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f'dropout must be in [0, 1), got {self.dropout}')
        if not (self.noise_m >= 0.0 and self.latency_s >= 0.0 and self.max_marker_speed > 0.0):
            raise ValueError('noise_m and latency_s must be >= 0, max_marker_speed > 0')
        return self

    def as_dict(self) -> dict:
        """Return the settings as a strike log records them."""
        return {'marker_nodes': list(self.marker_nodes), 'rate': self.rate,
                'noise_m': self.noise_m, 'latency_s': self.latency_s,
                'dropout': self.dropout, 'max_marker_speed': self.max_marker_speed,
                'seed': self.seed}


@dataclass(frozen=True)
class MarkerFrames:
    """What a motion capture saw of a throw: marker positions (NaN: not seen) at stamps."""

    stamps_ns: tuple             # the time of the state each frame shows (ns)
    marker_nodes: tuple          # the whip node each marker is on (1-based)
    positions: np.ndarray        # frames x markers x 3 (m), NaN where a marker was lost

    def as_dict(self) -> dict:
        """Return the frames as a log keeps them (None for a marker not seen)."""
        return {'stamps_ns': list(self.stamps_ns), 'marker_nodes': list(self.marker_nodes),
                'positions': [[None if np.isnan(p[0]) else [float(v) for v in p]
                               for p in frame] for frame in self.positions]}

    @classmethod
    def from_dict(cls, data) -> 'MarkerFrames':
        """Return the frames of `as_dict`'s object."""
        nan = [np.nan] * 3
        positions = np.asarray([[nan if p is None else p for p in frame]
                                for frame in data['positions']], float)
        return cls(tuple(int(s) for s in data['stamps_ns']), tuple(data['marker_nodes']),
                   positions.reshape(len(data['stamps_ns']), len(data['marker_nodes']), 3))

    @property
    def seen(self) -> float:
        """Return the share of marker positions seen."""
        return float(np.mean(~np.isnan(self.positions[..., 0]))) if self.positions.size else 0.0


class MotionCapture:
    """The model: `frames(stamps_ns, nodes)` of one throw's whip states -> MarkerFrames."""

    def __init__(self, settings: CaptureSettings = CaptureSettings()):
        """Return a motion capture with `settings` (checked)."""
        self.settings = settings.check()
        self._index = np.asarray(settings.marker_nodes) - 1

    def frames(self, stamps_ns, nodes) -> MarkerFrames:
        """Return what the camera saw of a throw whose whip states are (stamps, nodes)."""
        capture = Capture(self)
        for stamp, state in zip(stamps_ns, nodes):
            capture.add(stamp, state)
        return capture.frames()


def frame_stamps(state_stamps, rate: float) -> list:
    """Return the stamps of the frames a camera at `rate` takes of states at these stamps."""
    shutter = Shutter(rate)
    return [stamp for stamp in state_stamps if shutter.takes(stamp)]


class Capture:
    """One throw seen state by state (the node feeds it whip_state as it comes)."""

    def __init__(self, camera: MotionCapture):
        """Start a throw: no frame yet, the draws seeded at the first state."""
        self.camera, self._rng = camera, None
        self._shutter, self._last = Shutter(camera.settings.rate), None
        self.stamps, self.positions = [], []

    @property
    def unseen(self) -> int:
        """Return the frame instants so far that had no state of their own (a sparse feed)."""
        return self._shutter.unseen

    def add(self, stamp_ns: int, state) -> list:
        """Take one whip state; return the frames it gives ([] or [(stamp, positions)])."""
        settings = self.camera.settings
        if self._rng is None:
            first = np.asarray(state, float)
            self._rng = np.random.default_rng([settings.seed, zlib.crc32(first.tobytes())])
        if not self._shutter.takes(stamp_ns):
            return []
        state = np.asarray(state, float)
        true = state[self.camera._index]
        seen = (true + self._rng.normal(0.0, settings.noise_m, true.shape)).astype(np.float32)
        lost = self._rng.random(len(true)) < settings.dropout
        if self._last is not None:
            last_ns, last = self._last
            speed = np.linalg.norm(true - last, axis=1) / max((stamp_ns - last_ns) * 1e-9, 1e-12)
            lost |= speed > settings.max_marker_speed
        self._last = (stamp_ns, true)
        positions = seen.astype(float)
        positions[lost] = np.nan
        self.stamps.append(int(stamp_ns))
        self.positions.append(positions)
        return [(int(stamp_ns), positions)]

    def frames(self) -> MarkerFrames:
        """Return the frames so far."""
        count = len(self.stamps)
        shape = (count, len(self.camera._index), 3)
        return MarkerFrames(tuple(self.stamps), tuple(self.camera.settings.marker_nodes),
                            np.asarray(self.positions, float).reshape(shape))
