"""
Sweeps and frames: where a movement takes the whip, simulated on a model of it.

A sweep is the path of the scored nodes (11-25) at every physics step, simulated with no
target near: the episode runs to its end, and its nearest pass to any point can be read
off afterwards, exactly as the target sensor would have scored it (the same samples).
Frames are every node's centre at a motion capture's rate (the plant's whip_state rule:
every n-th control tick and the last, each stamped with the time of the state it shows);
a frame stamp is the end of its tick, so frames n ticks apart tell the rate.

A Simulator holds one whip model (the study's, or one identified from throws) and counts
the episodes it simulates: the planner's episodes, counted apart from throws on a plant.
"""
from dataclasses import dataclass, replace

import numpy as np
from whip_common.movement import Movement
from whip_common.study import EPISODE_DURATION, VIEWING_RATE
from whip_mocap.capture import FEED_RATE, MotionCapture
from whip_search.episode import EpisodeRunner
from whip_sim.model import ModelParams, WhipParams
from whip_sim.plant import WhipPlant

NO_TARGET = (1e3, 0.0, 0.0)     # m: far from every node, so an episode runs to its end
HIT_DISTANCE = ModelParams().target_radius + ModelParams().whip.node_radius   # m


@dataclass(frozen=True)
class Pass:
    """A sweep's nearest pass to a point: distance, physics step, scored node, the centre."""

    distance: float
    step: int                 # 0-based physics step (the sample after step + 1 steps)
    node: int                 # 0-based index among the scored nodes
    point: tuple              # the node's centre then (m)

    @property
    def hit(self) -> bool:
        """Tell whether a node centre came within target radius + node radius of the point."""
        return self.distance <= HIT_DISTANCE


class Sweep:
    """The scored nodes' centres after every physics step of one movement (steps x n x 3)."""

    def __init__(self, positions: np.ndarray, unstable: bool):
        """Return the sweep of `positions` (copied by the caller); `unstable` if it diverged."""
        self.positions, self.unstable = positions, unstable

    def nearest(self, xyz) -> Pass:
        """Return the pass nearest a point: what the target sensor would score for it."""
        offsets = self.positions - np.asarray(xyz, float)
        distances = np.nan_to_num(np.sqrt(np.einsum('kni,kni->kn', offsets, offsets)),
                                  nan=np.inf)
        step, node = np.unravel_index(int(distances.argmin()), distances.shape)
        return Pass(float(distances[step, node]), int(step), int(node),
                    tuple(float(v) for v in self.positions[step, node]))

    def point(self, step: int, node: int):
        """Return a scored node's centre after a step, or None past the sweep's end."""
        if step >= len(self.positions):
            return None
        return self.positions[step, node]

    @property
    def reach(self) -> float:
        """Return the farthest any scored node got from the shoulder (m)."""
        return float(np.sqrt(np.einsum('kni,kni->kn', self.positions, self.positions)).max())


@dataclass(frozen=True)
class Frames:
    """What a motion capture saw of a throw: every node's centre at stamped instants."""

    stamps_ns: tuple          # simulation time of each frame (ns)
    nodes: np.ndarray         # frames x nodes x 3 (m)

    def until(self, end_ns: int) -> 'Frames':
        """Return the frames stamped at or before `end_ns`."""
        keep = [i for i, s in enumerate(self.stamps_ns) if s <= end_ns]
        return Frames(tuple(self.stamps_ns[i] for i in keep), self.nodes[keep])

    def link_length(self) -> float:
        """Return the mean distance between neighbouring nodes (m): the whip's link length."""
        return float(np.linalg.norm(np.diff(self.nodes, axis=1), axis=2).mean())

    def as_dict(self) -> dict:
        """Return the frames as a log keeps them (exact floats)."""
        return {'stamps_ns': list(self.stamps_ns), 'nodes': self.nodes.tolist()}

    @classmethod
    def from_dict(cls, data) -> 'Frames':
        """Return the frames of `as_dict`'s object."""
        return cls(tuple(int(s) for s in data['stamps_ns']),
                   np.asarray(data['nodes'], float).reshape(len(data['stamps_ns']), -1, 3))


class FrameCapture:
    """An `after_step` hook that keeps every node's centre at the whip_state rule's ticks."""

    def __init__(self, runner: EpisodeRunner, every: int = 0, at_ns=()):
        """Capture `runner`'s plant every `every` ticks (0: none), and at stamps `at_ns`."""
        self._plant, self._schedule = runner.plant, runner.schedule
        self._every, self._also = every, set(at_ns)
        self.stamps, self.nodes, self._last = [], [], None

    def __call__(self, tick: int) -> None:
        """After tick `tick`'s physics: a frame if the rule shows it."""
        stamp = self._schedule.end_stamp_ns(tick)
        if self._schedule.view_due(tick, self._every) or stamp in self._also:
            self.stamps.append(stamp)
            self.nodes.append(self._plant.node_positions())
        self._last = tick

    def frames(self) -> Frames:
        """Return the frames, the episode's last instant included (as the plant sends it)."""
        schedule, last = self._schedule, self._last
        stamps, nodes = list(self.stamps), list(self.nodes)
        if last is not None and self._every and stamps[-1:] != [schedule.end_stamp_ns(last)]:
            stamps.append(schedule.end_stamp_ns(last))
            nodes.append(self._plant.node_positions())
        shape = (len(stamps), self._plant.params.whip.nodes, 3)
        return Frames(tuple(stamps), np.asarray(nodes, float).reshape(shape))


def whip_of(factors: dict) -> WhipParams:
    """Return the study's whip with fields scaled by `factors` (node_mass, link_length ...)."""
    nominal = WhipParams()
    return replace(nominal, **{name: float(getattr(nominal, name) * factor)
                               for name, factor in factors.items()})


class Simulator:
    """Movements simulated on one model of the whip; `episodes` counts them."""

    def __init__(self, whip: WhipParams = None, control_period: float = None,
                 duration: float = EPISODE_DURATION, pool=None):
        """
        Return a model of `whip` (the study's by default) at a control period.

        With `pool` (whip_search.pool.Pool) the batches (`probes`, `frames_of`) run on its
        workers, each on a model of its own: the same results, in order.
        """
        self.whip = whip or WhipParams()
        self.runner = EpisodeRunner(WhipPlant(ModelParams(whip=self.whip)),
                                    duration=duration, control_period=control_period)
        self.control_period = self.runner.control_period
        self.episodes = 0
        self._pool, self._key = pool, (self.whip, control_period, duration)

    def sweep(self, movement: Movement, steps: int = None) -> Sweep:
        """Simulate a movement with no target near; return what it swept (`steps`: so far)."""
        result = self.runner.run(movement, NO_TARGET, steps=steps)
        self.episodes += 1
        return Sweep(self.runner.plant.sensor.samples().copy(), result.unstable)

    def frames(self, movement: Movement, every: int = 0, at_ns=()) -> Frames:
        """Return the frames a motion capture sees every `every` ticks and at `at_ns`."""
        capture = FrameCapture(self.runner, every, at_ns)
        self.runner.run(movement, NO_TARGET, after_step=capture)
        self.episodes += 1
        return capture.frames()

    def probe(self, movement: Movement, xyz, step: int, node: int) -> tuple:
        """
        Return (the pass nearest `xyz`, the centre of scored node `node` after `step`).

        The centre is None past the sweep's end: what the planner reads of an episode that
        moves a pass (a forward difference). The episode runs only as far as that step
        (the rest of the sweep is not read): its nearest pass is the nearest up to it.
        """
        sweep = self.sweep(movement, steps=step + 1)
        point = sweep.point(step, node)
        return sweep.nearest(xyz), None if point is None else tuple(float(v) for v in point)

    def probes(self, params_list, xyz, step: int, node: int, should_stop=None):
        """
        Yield `probe` of each movement's params in order (over the pool if there is one).

        Stops early, yielding no more, once `should_stop()` is true.
        """
        stop = should_stop or (lambda: False)
        if self._pool is None:
            for params in params_list:
                if stop():
                    return
                yield self.probe(Movement.from_params(params), xyz, step, node)
            return
        jobs = [(self._key, tuple(params), tuple(xyz), step, node) for params in params_list]
        for outcome in self._pool.stream(_probe_in_worker, jobs, stop):
            self.episodes += 1
            yield outcome

    def frames_of(self, jobs) -> list:
        """Return `frames(movement, at_ns=stamps)` of each (movement, stamps), in order."""
        if self._pool is None:
            return [self.frames(movement, at_ns=stamps) for movement, stamps in jobs]
        found = list(self._pool.stream(_frames_in_worker, [
            (self._key, tuple(movement.params), tuple(stamps)) for movement, stamps in jobs]))
        self.episodes += len(found)
        return found

    def throw(self, movement: Movement, xyz, every: int):
        """(EpisodeResult, Frames) of a throw at a target, seen every `every` ticks."""
        capture = FrameCapture(self.runner, every)
        result = self.runner.run(movement, xyz, after_step=capture)
        return result, capture.frames()


_worker_models = {}        # a pool worker's Simulators, by (whip, control period, duration)


def _worker_model(key) -> Simulator:
    simulator = _worker_models.get(key)
    if simulator is None:
        if len(_worker_models) >= 4:          # a strike plans on a few whips at a time
            _worker_models.clear()
        simulator = _worker_models[key] = Simulator(*key)
    return simulator


def _probe_in_worker(job) -> tuple:
    key, params, xyz, step, node = job
    return _worker_model(key).probe(Movement.from_params(params), xyz, step, node)


def _frames_in_worker(job) -> Frames:
    key, params, stamps = job
    return _worker_model(key).frames(Movement.from_params(params), at_ns=stamps)


class SimulatedPlant:
    """
    The in-process stand-in of the plant node: a whip the planner does not know, a camera.

    `throw(movement, xyz)` returns (EpisodeResult, frames) as the plant node's episode
    does with what the strike sees of it: the plant's whip_state at the study's viewing
    rate (Frames), or, with `mocap` (CaptureSettings), the motion capture stand-in's
    markers (MarkerFrames): the same model as the mocap node's, fed the same states (the
    plant's whip_state at the mocap's feed rate), so the two give the same frames.
    """

    backend = 'inprocess'
    clock = 'lockstep'

    def __init__(self, whip: WhipParams = None, control_period: float = None,
                 duration: float = EPISODE_DURATION, mocap=None):
        """Return a plant with `whip` (the study's by default) and episodes of `duration` s."""
        self._simulator = Simulator(whip, control_period, duration)
        self.control_period, self.duration = self._simulator.control_period, duration
        self.whip = self._simulator.whip
        self.mocap = mocap
        rate = FEED_RATE if mocap is not None else VIEWING_RATE
        self._every = self._simulator.runner.schedule.ticks_per(rate)

    @property
    def sensing(self) -> str:
        """Return what the strike sees: 'mocap' or 'whip_state'."""
        return 'whip_state' if self.mocap is None else 'mocap'

    def throw(self, movement: Movement, xyz):
        """One throw: its result and what the camera saw."""
        result, frames = self._simulator.throw(movement, xyz, self._every)
        if self.mocap is None:
            return result, frames
        return result, MotionCapture(self.mocap).frames(frames.stamps_ns, frames.nodes)
