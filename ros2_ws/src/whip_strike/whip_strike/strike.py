"""
A strike at any target: planned in simulation, then adapted throw by throw on a plant.

1. Judge the reach: a target the model cannot strike at all (beyond its full stretch, or
   beyond what the atlas's strikes reach in its direction) ends the strike before any
   throw, out of reach (reach.py).
2. Plan on the model (planner.py): the atlas's nearest passes, then Newton steps, until
   the study's whip passes within AIM of the target.
3. Throw on the plant. A hit ends the strike. A miss is seen: its L*, closest node and
   time, and what the plant's sensing saw of the whole throw: its whip_state (every node,
   exactly) or a motion capture's markers (a few nodes, noisy, with gaps). On the wall
   clock a throw the plant's real-time guard stopped is kept as such, not fitted, and
   thrown again.
4. Identify the whip from the throws (identify.py); a target the identified whip cannot
   reach ends the strike, out of reach. Else plan again on the identified whip from the
   last movement thrown (and the atlas's passes), and throw that; again until a hit or
   `max_throws`. Where the throws confirm the whip the last plan was made on (the fit
   moves no field by more than its tolerance), or a plan repeats a movement thrown,
   planning again would redo a search already made: the throws left are BOBYQA's about
   the best throw.
The planner never reads the plant's whip: it sees only what a robot with a motion capture
sees. Without frames (a plant with whip_state off) the throws after the first are BOBYQA's
about the best throw, as `whip adapt` does.

The log (strike_log.py) holds both kinds of episode in order. A throw on the in-process
plant keeps `frames_sha256` instead of `frames`: that plant is deterministic, and a resume
throws the movement again for its frames and checks the digest. Resuming replays the
throws (a real plant's are never thrown again). A plan that a logged throw followed is
taken from the log (the throw records the movement and the whip it was planned on: all
the strike carries from one throw to the next); the planner's episodes after the last
logged throw are simulated again (deterministic) and checked against the log.
"""
from dataclasses import asdict
import math
from pathlib import Path
import time

from whip_common.episodes import difference, digest, GuardTripped
from whip_common.movement import Movement
from whip_common.targets import target_position
from whip_search.evaluation_log import LogError
from whip_search.pool import Pool
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
from whip_search.search import optimise, SearchStopped
from whip_search.target_search import default_log_path

from .identify import identify, same_whip
from .planner import Planner, PlannerSettings
from .reach import reach
from .simulator import HIT_DISTANCE, Simulator, whip_of
from .strike_log import (
    deadlines_of,
    frames_of,
    MODEL,
    read_strike,
    strike_settings,
    StrikeLog,
    StrikeResult,
)

MAX_THROWS = 10
THROW_LIMIT = 1000
MAX_WORKERS = 64               # planning processes
FALLBACK_STEP = 0.02           # BOBYQA about the best throw, when no frames are seen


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
        settings = strike_settings(self.xyz, plant, atlas, max_throws, asdict(self.planner))
        self.log_path = Path(log_path or default_log_path('strike'))
        self.log = StrikeLog(self.log_path, settings, resume)

    def run(self, on_throw=None, on_episode=None, should_stop=None) -> StrikeResult:
        """Plan, throw, identify and plan again until a hit or the throws run out."""
        start = time.perf_counter()
        self._on_throw, self._on_episode = on_throw, on_episode
        self._should_stop = should_stop or (lambda: False)
        self._thrown, self._planning_s, self._replayed = [], 0.0, 0
        self._provenance, self._simulated, self._fit_rms = None, 0, None
        self._whip, self._reach = dict(MODEL), None
        finished = self._finished()
        if finished is not None:
            self.log.close()
            return finished
        stopped = False
        self._pool = Pool(self.workers) if self.workers > 1 else None
        try:
            self._strike()
        except SearchStopped:
            stopped = True
        finally:
            self.log.close()
            if self._pool is not None:
                self._pool.close()
            # A caller's callbacks often hold the strike (its feedback counts episodes): let
            # go of them, or the pair is freed only by a cyclic collection, sweeps and all.
            self._on_throw = self._on_episode = None
        return self._result(time.perf_counter() - start, stopped)

    def _strike(self) -> None:
        """Throw until a hit, the throws are spent, or the target proves out of reach."""
        if self._beyond(None):
            return
        whip, movement = self._logged_plan() or (self._whip, self._plan(self._whip, []))
        self._whip = whip
        while len(self._thrown) < self.max_throws:
            record, frames = self._throw(movement, self._whip)
            if record['hit'] or len(self._thrown) >= self.max_throws:
                return
            if record.get('guard_tripped'):
                continue        # the robot stopped it: nothing learned, the same movement again
            if len(frames.stamps_ns) < 2:
                return self._search_without_frames(self._whip)
            logged = self._logged_plan()
            if logged is not None:
                self._whip, movement = logged
                continue
            identified = self._identify(self._whip)
            if self._beyond(identified):
                return
            if same_whip(identified, self._whip):
                # The throws confirm the whip the last plan was made on: planning on it
                # again would only go on with the search already made.
                return self._search_without_frames(self._whip)
            self._whip = identified
            movement = self._plan(self._whip, [self._thrown[-1][0]])
            if list(movement) in [params for params, _, _ in self._thrown]:
                return self._search_without_frames(self._whip)

    def _beyond(self, identified) -> bool:
        """
        Judge the target's reach: on the model and its atlas, or on the identified whip.

        Out of reach, the verdict is the log's last record and the strike ends.
        """
        if identified is None:
            self._reach = reach(self.xyz, atlas=self.atlas)
        else:
            self._reach = reach(self.xyz, whip_of(identified))
        if not self._reach.out_of_reach:
            return False
        self.log.write({'kind': 'out_of_reach', 'margin_m': self._reach.margin_m,
                        'why': self._reach.why})
        return True

    @property
    def simulated_episodes(self) -> int:
        """Return the planner's episodes so far."""
        return self._simulated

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
        """Fit the whip to the throws seen (not those the guard stopped); its factors."""
        t0 = time.perf_counter()
        throws = [(Movement.from_params(p), frames) for p, record, frames in self._thrown
                  if not record.get('guard_tripped')]

        def heard(factors, movement):
            self._simulated_episode({'kind': 'simulated', 'model': 'fit', 'whip': factors,
                                     'purpose': 'identify', 'params': list(movement.params),
                                     'l_star': None, 'hit': False, 'distance': None})
        found = identify(throws, self.control_period, self.duration, start=whip,
                         on_episode=heard, pool=self._pool)
        self._planning_s += time.perf_counter() - t0
        self._fit_rms = found.rms_m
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
        """Throw a movement on the plant (or replay it from the log): (record, frames)."""
        if self._should_stop():
            raise SearchStopped()
        params = tuple(float(v) for v in params)
        logged = self.log.next_logged('throw', params)
        if logged is not None:
            record, frames = logged, self._logged_frames(logged)
            self._replayed += 1
            self._planning_s = logged['planning_s']      # not the time replaying took
        else:
            record, frames = self._thrown_now(params, whip)
        self._thrown.append((list(params), record, frames))
        self.log.write(record)
        if self._on_throw:
            self._on_throw(record, self._best())
        return record, frames

    def _thrown_now(self, params, whip: dict):
        """Throw a movement on the plant: (its record, what was seen)."""
        t0 = time.perf_counter()
        try:
            result, frames = self.plant.throw(Movement.from_params(params), self.xyz)
            tripped = None
        except GuardTripped as error:
            result, frames, tripped = error.result, error.frames, str(error)
        self._check_provenance(result.provenance)
        record = {'kind': 'throw', 'throw': len(self._thrown) + 1, 'params': list(params),
                  'l_star': math.inf if tripped else result.l_star,
                  'hit': bool(result.hit and not tripped),
                  'closest_node': result.closest_node, 'closest_time': result.closest_time,
                  'end_time': result.end_time, 'wall_s': time.perf_counter() - t0,
                  'planned_on': whip, 'planning_s': self._planning_s}
        if self._fit_rms is not None:
            record['fit_rms_m'] = self._fit_rms
        if self.plant.clock == 'wall':
            record.update(deadline_misses=result.deadline_misses,
                          longest_miss_run=result.longest_miss_run,
                          guard_tripped=tripped is not None)
        record.update(**self._frames_record(frames), provenance=result.provenance)
        return record, frames

    def _frames_record(self, frames) -> dict:
        """
        Return what the log keeps of a throw's frames: all of them, or their digest.

        An in-process plant is deterministic: its frames are the throw thrown again, so the
        log keeps their digest alone (a resume throws again and checks it).
        """
        if self.plant.backend == 'inprocess':
            return {'frames_sha256': digest(frames.as_dict())}
        return {'frames': frames.as_dict()}

    def _logged_frames(self, logged: dict):
        """Return a logged throw's frames: from the log, or the in-process plant again."""
        if 'frames' in logged:
            return frames_of(logged)
        _, frames = self.plant.throw(Movement.from_params(logged['params']), self.xyz)
        if digest(frames.as_dict()) != logged.get('frames_sha256'):
            raise LogError(f'{self.log_path}: throw {logged["throw"]} thrown again does not '
                           "give its logged frames: the plant's whip is not the log's")
        return frames

    def _finished(self):
        """Return the StrikeResult of a resumed log that holds a whole strike, else None."""
        throws = [r for r in self.log.logged if r.get('kind') == 'throw']
        ended = any(r.get('kind') == 'out_of_reach' for r in self.log.logged)
        if not ended and not (throws and (throws[-1]['hit'] or len(throws) >= self.max_throws)):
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
        """
        BOBYQA about the best throw on the plant, for the throws left.

        A movement already thrown (BOBYQA's first point is the best throw) is answered
        from its throw, not thrown again: each throw left is a new movement.
        """
        left = self.max_throws - len(self._thrown)
        if left <= 0:
            return
        thrown = {tuple(params): record for params, record, _ in self._thrown}

        def evaluate(params):
            record = thrown.get(tuple(float(v) for v in params))
            if record is None:
                record, _ = self._throw(params, whip)
            return record['l_star'], record['hit']
        optimise(evaluate, 'bobyqa', lower=LOWER_BOUNDS, upper=UPPER_BOUNDS,
                 max_evaluations=left + 1, start=self._best()[1]['params'],
                 step=FALLBACK_STEP, should_stop=lambda: self._should_stop() or len(
                     self._thrown) >= self.max_throws)
        if self._should_stop():
            raise SearchStopped()

    def _best(self):
        """Return (index, record) of the best throw so far."""
        index = min(range(len(self._thrown)), key=lambda i: self._thrown[i][1]['l_star'])
        return index, self._thrown[index][1]

    def _result(self, wall_s: float, stopped: bool) -> StrikeResult:
        found = {'sensing': self.plant.sensing, 'clock': self.plant.clock,
                 'out_of_reach': bool(self._reach and self._reach.out_of_reach),
                 'reach_margin_m': self._reach.margin_m if self._reach else None,
                 'reach_why': self._reach.why if self._reach else '',
                 'deadlines': [deadlines_of(record) for _, record, _ in self._thrown]
                 if self.plant.clock == 'wall' else []}
        if not self._thrown:
            return StrikeResult(self.xyz, False, 0, math.inf, [], self._simulated,
                                self._planning_s, wall_s, str(self.log_path), self._whip,
                                stopped, **found)
        _, best = self._best()
        return StrikeResult(self.xyz, bool(best['hit']), len(self._thrown),
                            float(best['l_star']), list(best['params']), self._simulated,
                            self._planning_s, wall_s, str(self.log_path), self._whip, stopped,
                            self._replayed, **found)


def _same(a, b) -> bool:
    return a == b or (a is None and b is None) or (
        isinstance(a, float) and isinstance(b, float) and math.isinf(a) and math.isinf(b))
