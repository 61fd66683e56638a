"""
A strike at any target: planned in simulation, then adapted throw by throw on a plant.

1. Plan on the model (planner.py): the atlas's nearest passes, then Newton steps, until
   the study's whip passes within AIM of the target.
2. Throw on the plant. A hit ends the strike. A miss is seen: its L*, closest node and
   time, and the motion capture's frames of the whole throw (whip_state).
3. Identify the whip from the throws' frames (identify.py), plan again on the identified
   whip from the last movement thrown (and the atlas's passes), and throw that; again
   until a hit or `max_throws`. Where the throws confirm the whip the last plan was made
   on (the fit moves no field by more than its tolerance), or a plan repeats a movement
   thrown, planning again would redo a search already made: the throws left are BOBYQA's
   about the best throw.
The planner never reads the plant's whip: it sees only what a robot with a motion
capture sees. Without frames (a plant with whip_state off) the throws after the first
are BOBYQA's about the best throw, as `whip adapt` does.

One log holds both kinds of episode, numbered in order (`evaluation`), each with its
`kind`: `simulated` (the planner's, on its model: `model`, `purpose`, `params`, `l_star`,
`hit`, `distance`) and `throw` (on the plant: `throw`, `params`, `l_star`, `hit`,
`closest_node`, `closest_time`, `end_time`, `wall_s`, `frames`, `provenance`, and
`planned_on`: the whip it was planned on). A throw on the in-process plant keeps
`frames_sha256` instead of `frames`: that plant is deterministic, and a resume throws the
movement again for its frames and checks the digest. Resuming replays the throws (a real
plant's are never thrown again). A plan that a logged throw followed is taken from the log
(the throw records the movement and the whip it was planned on: all the strike carries from
one throw to the next); the planner's episodes after the last logged throw are simulated
again (deterministic) and checked against the log.
"""
from dataclasses import asdict, dataclass
import math
import time

from whip_common.episodes import difference, digest
from whip_common.movement import Movement
from whip_common.targets import target_position
from whip_search.evaluation_log import EvaluationLog, log_exists, LogError, read_log
from whip_search.pool import Pool
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
from whip_search.search import optimise, SearchStopped
from whip_search.target_search import default_log_path

from .identify import identify, same_whip
from .planner import Planner, PlannerSettings
from .simulator import Frames, HIT_DISTANCE, Simulator, whip_of

STRIKE_FORMAT = 1
MAX_THROWS = 10
THROW_LIMIT = 1000
MAX_WORKERS = 64               # planning processes
FALLBACK_STEP = 0.02           # BOBYQA about the best throw, when no frames are seen
MODEL = {'node_mass': 1.0, 'link_length': 1.0, 'stiffness': 1.0, 'damping': 1.0}


@dataclass
class StrikeResult:
    """What a strike found: the best throw, throws and simulated episodes, times."""

    target: list
    hit: bool
    throws: int
    l_star: float
    params: list
    simulated_episodes: int
    planning_s: float
    wall_s: float
    log: str
    whip: dict                   # the whip the last throw was planned on (factors)
    stopped: bool = False
    replayed: int = 0            # throws taken from a resumed log

    def as_dict(self) -> dict:
        """Return `whip strike --json`'s object."""
        return {'target': self.target, 'hit': self.hit, 'throws': self.throws,
                'l_star': self.l_star, 'params': self.params,
                'simulated_episodes': self.simulated_episodes,
                'planning_s': self.planning_s, 'wall_s': self.wall_s, 'log': self.log}


class StrikeLog:
    """The strike's log: episodes written in order, or replayed from a resumed log."""

    def __init__(self, path, settings: dict, resume: bool):
        """Open `path` (refused if it exists, unless resumed with the same settings)."""
        self.path, self.logged, self.count = path, [], 0
        if path.is_dir():
            raise ValueError(f'{path} is a directory, not a log file')
        if resume:
            if not log_exists(path):
                raise LogError(f'{path}: no such log to resume')
            logged, self.logged = read_log(path)
            if logged != settings:
                changed = sorted(k for k in set(settings) | set(logged or {})
                                 if (logged or {}).get(k) != settings.get(k))
                raise LogError(f'{path} was made with other settings ({", ".join(changed)} '
                               'differ): resume it with the settings it records')
        path.parent.mkdir(parents=True, exist_ok=True)
        self._log = EvaluationLog(path, settings, append=resume)

    def next_logged(self, kind: str, params):
        """Return the logged record of the next episode, or None past the log's end."""
        if self.count >= len(self.logged):
            return None
        record = self.logged[self.count]
        if record.get('kind') != kind or record['params'] != list(params):
            raise LogError(f'{self.path}: evaluation {self.count + 1} differs from what the '
                           'strike asks now; the log is not of this strike')
        return record

    def write(self, record: dict) -> None:
        """Count an episode; log it unless it was replayed."""
        self.count += 1
        if self.count > len(self.logged):
            self._log.write({'evaluation': self.count, **record})

    def close(self) -> None:
        """Close the file."""
        self._log.close()


class Strike:
    """One strike at a target over a plant (`throw(movement, xyz)`); see the module."""

    def __init__(self, *, target, plant, atlas, max_throws: int = MAX_THROWS,
                 log_path=None, resume: bool = False,
                 planner: PlannerSettings = PlannerSettings(), workers: int = 1):
        """
        Check everything before anything is thrown; ValueError or LogError if wrong.

        `workers` > 1 plans on that many processes (a gradient's episodes, a fit's throws
        side by side): the same plans and log, sooner.
        """
        if not 1 <= max_throws <= THROW_LIMIT:
            raise ValueError(f'max_throws must be in 1..{THROW_LIMIT}, got {max_throws}')
        if not 1 <= workers <= MAX_WORKERS:
            raise ValueError(f'workers must be in 1..{MAX_WORKERS}, got {workers}')
        self.workers = workers
        self.xyz = [float(v) for v in target_position(target)]
        self.plant, self.atlas, self.max_throws = plant, atlas, max_throws
        self.planner = planner.check()
        self.control_period, self.duration = float(plant.control_period), float(plant.duration)
        settings = {'strike': STRIKE_FORMAT, 'target': self.xyz, 'atlas': atlas.sha256,
                    'backend': plant.backend, 'control_period': self.control_period,
                    'duration': self.duration,
                    'max_throws': max_throws,
                    'planner': asdict(self.planner)}
        from pathlib import Path
        self.log_path = Path(log_path or default_log_path('strike'))
        self.log = StrikeLog(self.log_path, settings, resume)

    def run(self, on_throw=None, on_episode=None, should_stop=None) -> StrikeResult:
        """Plan, throw, identify and plan again until a hit or the throws run out."""
        start = time.perf_counter()
        self._on_throw, self._on_episode = on_throw, on_episode
        self._should_stop = should_stop or (lambda: False)
        self._thrown, self._planning_s, self._replayed = [], 0.0, 0
        self._provenance, self._simulated = None, 0
        whip, stopped = dict(MODEL), False
        finished = self._finished()
        if finished is not None:
            self.log.close()
            return finished
        self._pool = Pool(self.workers) if self.workers > 1 else None
        try:
            whip, movement = self._logged_plan() or (whip, self._plan(whip, []))
            while len(self._thrown) < self.max_throws:
                result, frames = self._throw(movement, whip)
                if result['hit']:
                    break
                if len(self._thrown) >= self.max_throws:
                    break
                if len(frames.stamps_ns) < 2:
                    self._search_without_frames(whip)
                    break
                logged = self._logged_plan()
                if logged is not None:
                    whip, movement = logged
                    continue
                identified = self._identify(whip)
                if same_whip(identified, whip):
                    # The throws confirm the whip the last plan was made on: planning
                    # on it again would only go on with the search already made.
                    self._search_without_frames(whip)
                    break
                whip = identified
                movement = self._plan(whip, [self._thrown[-1][0]])
                if list(movement) in [params for params, _, _ in self._thrown]:
                    self._search_without_frames(whip)
                    break
        except SearchStopped:
            stopped = True
        finally:
            self.log.close()
            if self._pool is not None:
                self._pool.close()
        return self._result(time.perf_counter() - start, whip, stopped)

    @property
    def simulated_episodes(self) -> int:
        """Return the planner's episodes so far."""
        return self._simulated

    # -- planning -----------------------------------------------------------------------
    def _plan(self, whip: dict, starts) -> tuple:
        """Plan on a model of `whip` (factors); return the movement's params."""
        t0 = time.perf_counter()
        label = 'model' if whip == MODEL else 'identified'
        simulator = Simulator(whip_of(whip), self.control_period, self.duration, self._pool)

        def heard(purpose, params, distance):
            hit = distance <= HIT_DISTANCE
            distance = distance if math.isfinite(distance) else None
            self._simulated_episode({'kind': 'simulated', 'model': label, 'whip': whip,
                                     'purpose': purpose, 'params': list(params),
                                     'l_star': 0.0 if hit else distance, 'hit': hit,
                                     'distance': distance})
        plan = Planner(simulator, self.atlas, self.planner, on_episode=heard,
                       should_stop=self._should_stop).plan(self.xyz, starts)
        self._planning_s += time.perf_counter() - t0
        return plan.params

    def _logged_plan(self):
        """
        Return (whip, params) of the next logged throw if a plan chose it, else None.

        A resumed log's planner episodes up to that throw are counted, not simulated again:
        the throw records what the plan found, the nearest of the plan's episodes (the
        planner's rule). A throw that follows no plan (BOBYQA's about the best throw) or
        comes after a plan that repeated a throw gives None: the strike goes on as it went.
        """
        logged = self.log.logged[self.log.count:]
        upto = next((i for i, r in enumerate(logged) if r.get('kind') != 'simulated'), None)
        if upto is None or logged[upto].get('kind') != 'throw':
            return None
        throw, planned = logged[upto], [r for r in logged[:upto] if r['model'] != 'fit']
        if not planned or throw['params'] in [params for params, _, _ in self._thrown]:
            return None
        nearest = min(planned, key=lambda r: math.inf if r['distance'] is None else r['distance'])
        if nearest['params'] != throw['params']:
            return None
        for record in logged[:upto]:
            self._simulated += 1
            self.log.write(record)
            if self._on_episode:
                self._on_episode(record)
        return throw['planned_on'], tuple(throw['params'])

    def _identify(self, whip: dict) -> dict:
        """Fit the whip to the throws' frames; return its factors."""
        t0 = time.perf_counter()
        throws = [(Movement.from_params(p), frames) for p, _, frames in self._thrown]

        def heard(factors, movement):
            self._simulated_episode({'kind': 'simulated', 'model': 'fit', 'whip': factors,
                                     'purpose': 'identify', 'params': list(movement.params),
                                     'l_star': None, 'hit': False, 'distance': None})
        found = identify(throws, self.control_period, self.duration, start=whip,
                         on_episode=heard, pool=self._pool)
        self._planning_s += time.perf_counter() - t0
        return found.factors

    def _simulated_episode(self, record: dict) -> None:
        """Count and log one of the planner's episodes (checked against a resumed log)."""
        logged = self.log.next_logged('simulated', record['params'])
        if logged is not None and (logged.get('whip') != record['whip'] or
                                   not _same(logged['distance'], record['distance'])):
            raise LogError(f'{self.log_path}: simulated episode {self.log.count + 1} gives '
                           f'{record["distance"]!r}, the log {logged["distance"]!r}: the '
                           'model changed')
        self._simulated += 1
        self.log.write(record)
        if self._on_episode:
            self._on_episode(record)

    # -- throwing -----------------------------------------------------------------------
    def _throw(self, params, whip: dict):
        """Throw a movement on the plant (or replay it from the log): (record, Frames)."""
        if self._should_stop():
            raise SearchStopped()
        params = tuple(float(v) for v in params)
        logged = self.log.next_logged('throw', params)
        if logged is not None:
            record, frames = logged, self._logged_frames(logged)
            self._replayed += 1
            self._planning_s = logged['planning_s']      # not the time replaying took
        else:
            t0 = time.perf_counter()
            result, frames = self.plant.throw(Movement.from_params(params), self.xyz)
            self._check_provenance(result.provenance)
            record = {'kind': 'throw', 'throw': len(self._thrown) + 1, 'params': list(params),
                      'l_star': result.l_star, 'hit': result.hit,
                      'closest_node': result.closest_node,
                      'closest_time': result.closest_time, 'end_time': result.end_time,
                      'wall_s': time.perf_counter() - t0, 'planned_on': whip,
                      'planning_s': self._planning_s, **self._frames_record(frames),
                      'provenance': result.provenance}
        self._thrown.append((list(params), record, frames))
        self.log.write(record)
        if self._on_throw:
            self._on_throw(record, self._best())
        return record, frames

    def _frames_record(self, frames: Frames) -> dict:
        """
        Return what the log keeps of a throw's frames: all of them, or their digest.

        An in-process plant is deterministic: its frames are the throw thrown again, so the
        log keeps their digest alone (a resume throws again and checks it).
        """
        if self.plant.backend == 'inprocess':
            return {'frames_sha256': digest(frames.as_dict())}
        return {'frames': frames.as_dict()}

    def _logged_frames(self, logged: dict) -> Frames:
        """Return a logged throw's frames: from the log, or the in-process plant again."""
        if 'frames' in logged:
            return Frames.from_dict(logged['frames'])
        _, frames = self.plant.throw(Movement.from_params(logged['params']), self.xyz)
        if digest(frames.as_dict()) != logged.get('frames_sha256'):
            raise LogError(f'{self.log_path}: throw {logged["throw"]} thrown again does not '
                           "give its logged frames: the plant's whip is not the log's")
        return frames

    def _finished(self):
        """Return the StrikeResult of a resumed log that holds a whole strike, else None."""
        throws = [r for r in self.log.logged if r.get('kind') == 'throw']
        if not throws or not (throws[-1]['hit'] or len(throws) >= self.max_throws):
            return None
        return read_strike(self.log_path, replayed=len(throws))

    def _check_provenance(self, provenance: dict) -> None:
        if self._provenance is None:
            self._provenance = provenance
            return
        changed = difference(self._provenance, provenance)
        if changed:
            from whip_search.target_search import MixedProvenance
            raise MixedProvenance(f'the plant or controller changed during the strike '
                                  f'({changed}): start a new strike')

    def _search_without_frames(self, whip: dict) -> None:
        """BOBYQA about the best throw on the plant, for the throws left."""
        left = self.max_throws - len(self._thrown)
        if left <= 0:
            return

        def evaluate(params):
            record, _ = self._throw(params, whip)
            return record['l_star'], record['hit']
        optimise(evaluate, 'bobyqa', lower=LOWER_BOUNDS, upper=UPPER_BOUNDS,
                 max_evaluations=left, should_stop=self._should_stop,
                 start=self._best()[1]['params'], step=FALLBACK_STEP)

    def _best(self):
        """Return (index, record) of the best throw so far."""
        index = min(range(len(self._thrown)), key=lambda i: self._thrown[i][1]['l_star'])
        return index, self._thrown[index][1]

    def _result(self, wall_s: float, whip: dict, stopped: bool) -> StrikeResult:
        if not self._thrown:
            return StrikeResult(self.xyz, False, 0, math.inf, [], self._simulated,
                                self._planning_s, wall_s, str(self.log_path), whip, stopped)
        _, best = self._best()
        return StrikeResult(self.xyz, bool(best['hit']), len(self._thrown),
                            float(best['l_star']), list(best['params']), self._simulated,
                            self._planning_s, wall_s, str(self.log_path), whip, stopped,
                            self._replayed)


def read_strike(log_path, replayed: int = 0) -> StrikeResult:
    """Return a strike's result from its log (LogError if it is not a strike's)."""
    settings, records = read_log(log_path)
    if not settings or 'strike' not in settings:
        raise LogError(f'{log_path} is not a strike log')
    throws = [r for r in records if r.get('kind') == 'throw']
    simulated = sum(r.get('kind') == 'simulated' for r in records)
    planning_s = throws[-1]['planning_s'] if throws else 0.0
    wall_s = planning_s + sum(r['wall_s'] for r in throws)
    if not throws:
        return StrikeResult(settings['target'], False, 0, math.inf, [], simulated, planning_s,
                            wall_s, str(log_path), dict(MODEL), replayed=replayed)
    best = min(throws, key=lambda r: r['l_star'])
    return StrikeResult(settings['target'], bool(best['hit']), len(throws),
                        float(best['l_star']), list(best['params']), simulated, planning_s,
                        wall_s, str(log_path), throws[-1]['planned_on'], replayed=replayed)


def _same(a, b) -> bool:
    return a == b or (a is None and b is None) or (
        isinstance(a, float) and isinstance(b, float) and math.isinf(a) and math.isinf(b))
