"""
A search of one target over any episode runner, logged evaluation by evaluation.

Every caller (the optimiser node, `whip reproduce`, the benchmarks, the studies) builds a
TargetSearch with keywords and calls `run`:

    TargetSearch(target=3, episodes=EpisodeRunner(), budget=39, log_path=path).run()

`episodes` is an Episodes (below): `episodes.run(movement, xyz)` returns an EpisodeResult,
and it names its `backend` and `control_period`; a BatchEpisodes (a worker pool) also has
`run_batch(movements, xyz)`, and a CMA-ES generation is evaluated at once.
"""
from dataclasses import dataclass, replace
import os
from pathlib import Path
import time
from typing import Protocol, runtime_checkable

from whip_common.episodes import difference
from whip_common.limits import check_seed
from whip_common.output import runs_directory
from whip_common.targets import target_position

from .episode_result import EpisodeResult
from .evaluation_log import (
    EvaluationLog,
    log_exists,
    LogError,
    resumable_records,
    search_settings,
)
from .primitives import DEFAULT_PRIMITIVE
from .primitives import primitive as primitive_named
from .search import (
    best_of,
    DEFAULT_OPTIMISER,
    Evaluation,
    MAX_BUDGET,
    MAX_EVALUATIONS,
    optimise,
    optimiser_named,
    OPTIMISERS,
    SearchResult,
)


def default_log_path(target, directory=None) -> Path:
    """
    Return a new log's path: what it is, date, time, pid and a counter, in `directory`.

    `target` is a study target (`target3-...`), a point (`target-xyz-...`) or a name
    ('campaign', 'strike'); `directory` defaults to runs/.
    """
    if isinstance(target, str):
        name = target
    else:
        name = f'target{target}' if isinstance(target, int) else 'target-xyz'
    stamp = f'{time.strftime("%Y%m%d-%H%M%S")}-{os.getpid()}-{time.time_ns() % 10**6:06d}'
    return Path(directory or runs_directory()) / f'{name}-{stamp}.jsonl'


@dataclass(frozen=True)
class SearchSpec:
    """Which search: the optimiser, its seed (stochastic ones only) and the primitive."""

    optimiser: str = DEFAULT_OPTIMISER
    seed: int = 1
    primitive: str = DEFAULT_PRIMITIVE

    def check(self) -> 'SearchSpec':
        """Self, or ValueError naming what is wrong."""
        optimiser_named(self.optimiser)
        primitive_named(self.primitive)
        check_seed(self.seed)
        return self

    @property
    def logged_seed(self):
        """Return the seed as the log records it: None for DIRECT-L, which has none."""
        return self.seed if OPTIMISERS[self.optimiser].stochastic else None


class SearchFinished(Exception):
    """A resumed log holds a finished search (a hit, or the whole budget): nothing to do."""

    def __init__(self, log_path, result: SearchResult):
        """Return the finished search of `log_path` and its best evaluation."""
        super().__init__(f'{log_path} holds a finished search: {result.evaluations} '
                         f'evaluations, {"hit" if result.hit else "no hit"}')
        self.result = result


@runtime_checkable
class Episodes(Protocol):
    """
    What a search runs its episodes on.

    EpisodeRunner (in-process), NodeEpisodes (the nodes), PooledEpisodes (either, with
    batches over workers).
    """

    backend: str
    control_period: float

    def run(self, movement, xyz) -> EpisodeResult:
        """Run one episode of `movement` against the target at `xyz`."""


@runtime_checkable
class BatchEpisodes(Episodes, Protocol):
    """Episodes that also run several independent movements at once (a worker pool)."""

    def run_batch(self, movements, xyz) -> list:
        """Run the episodes of `movements`, in order: the results of one at a time."""


class MixedProvenance(RuntimeError):
    """Evaluations made by different plants or controllers would be mixed in one search."""


class PooledEpisodes:
    """Episodes one at a time from `episodes`, batches from `run_all` (the same results)."""

    def __init__(self, episodes, run_all):
        """`run_all([(movement, xyz)])` -> [EpisodeResult], in order, side by side."""
        self.episodes, self.run_all = episodes, run_all
        self.backend, self.control_period = episodes.backend, episodes.control_period

    def run(self, movement, xyz):
        """One episode."""
        return self.episodes.run(movement, xyz)

    def run_batch(self, movements, xyz):
        """Several independent episodes at once."""
        return self.run_all([(m, xyz) for m in movements])


class LoggedEvaluations:
    """
    A run's evaluations: replayed from its log when resumed, else run and logged.

    Every evaluation made by an episode is checked to come from the plant and controller
    of the run's first (or logged) one: a mix is refused with MixedProvenance.
    """

    def __init__(self, log_path, settings: dict, resume: bool = False):
        """Return the evaluations of `log_path` to replay (with `resume`), none otherwise."""
        self.log_path, self.settings, self.resume = Path(log_path), settings, resume
        if self.log_path.is_dir():
            raise ValueError(f'{self.log_path} is a directory, not a log file')
        self.logged, self.provenance = [], None
        if resume and log_exists(self.log_path):
            self.logged = resumable_records(self.log_path, settings)
            if self.logged:
                self.provenance = self.logged[0]['provenance']
        self.replayed = 0
        self._log = None

    def start(self) -> None:
        """Open the log for writing (appending to a resumed one)."""
        self.log_path.parent.mkdir(parents=True, exist_ok=True)
        self._log = EvaluationLog(self.log_path, self.settings,
                                  append=self.resume and log_exists(self.log_path))

    def close(self) -> None:
        """Close the log."""
        if self._log is not None:
            self._log.close()

    def replay(self, params, **fields):
        """
        Return the logged (l_star, hit) of the next evaluation, or None past the log's end.

        LogError if the logged evaluation is not these params (and `fields`, e.g. target).
        """
        if self.replayed >= len(self.logged):
            return None
        record = self.logged[self.replayed]
        if record['params'] != params or any(record.get(k) != v for k, v in fields.items()):
            raise LogError(f'{self.log_path}: evaluation {record["evaluation"]} differs from '
                           'what the run asks now; the log is not of this run')
        self.replayed += 1
        return record['l_star'], record['hit']

    def score(self, result):
        """(l_star, hit) of an episode, after checking it comes from this run's plant."""
        if self.provenance is None:
            self.provenance = result.provenance
        else:
            changed = difference(self.provenance, result.provenance)
            if changed:
                where = ('the log was made by another plant or controller' if self.logged
                         else 'the plant or controller changed during the run')
                raise MixedProvenance(f'{where} ({changed}): its evaluations cannot be mixed '
                                      'with these; start a new log')
        return result.l_star, result.hit

    def write(self, number: int, record: dict) -> None:
        """Log evaluation `number` (unless it was replayed) with the run's provenance."""
        if number > len(self.logged):
            self._log.write({'evaluation': number, **record, 'provenance': self.provenance})


class TargetSearch:
    """
    One target's search: its spec, budget, log and the episodes it runs.

    With `resume`, the log of an interrupted search with the same settings is continued:
    every search is deterministic for its seed, so the logged evaluations are fed back to
    the optimiser without simulating them again (`replay`), and the search goes on from
    where it stopped; the result equals an uninterrupted run's. A larger budget than the
    log's extends a finished search. `start` and `step` start CMA-ES or BOBYQA about a
    known movement.
    """

    def __init__(self, *, target, episodes, budget: int = MAX_EVALUATIONS,
                 spec: SearchSpec = SearchSpec(), log_path=None, resume: bool = False,
                 start=None, step: float = None):
        """Check everything before anything is written; ValueError or LogError if wrong."""
        if not 1 <= budget <= MAX_BUDGET:
            raise ValueError(f'max_evaluations must be in 1..{MAX_BUDGET}, got {budget}')
        self.spec = spec.check()
        self.primitive = primitive_named(spec.primitive)
        self.target, self.xyz = target, target_position(target)
        self.episodes, self.budget = episodes, budget
        self.start, self.step = start, step
        settings = search_settings(
            self.xyz, episodes.backend, episodes.control_period, budget, spec.optimiser,
            spec.logged_seed, spec.primitive, start, step)
        self.evaluations = LoggedEvaluations(log_path or default_log_path(target), settings,
                                             resume)
        self.log_path, self.settings = self.evaluations.log_path, settings

    @property
    def finished(self) -> bool:
        """Whether the resumed log already holds the whole search."""
        logged = self.evaluations.logged
        return bool(logged) and (logged[-1]['hit'] or len(logged) >= self.budget)

    def run(self, on_evaluation=None, should_stop=None) -> SearchResult:
        """Search, logging every evaluation; SearchFinished if the log holds it all."""
        if self.finished:
            raise SearchFinished(self.log_path, best_of(
                [_evaluation(r) for r in self.evaluations.logged], 0.0))
        self._on_evaluation = on_evaluation
        batch = self.evaluate_batch if isinstance(self.episodes, BatchEpisodes) else None
        self.evaluations.start()
        try:
            result = optimise(self.evaluate, self.spec.optimiser, self.spec.seed,
                              self.primitive.lower, self.primitive.upper, self.budget,
                              on_evaluation=self.record, should_stop=should_stop,
                              evaluate_batch=batch, start=self.start, step=self.step)
        finally:
            self.evaluations.close()
        return replace(result, replayed=self.evaluations.replayed)

    def replay(self, params):
        """Return the logged (l_star, hit) of the next evaluation, or None past the log's end."""
        return self.evaluations.replay(params)

    def evaluate(self, params):
        """(l_star, hit) of a parameter vector: replayed from the log, or an episode."""
        answer = self.replay(params)
        if answer is None:
            answer = self.evaluations.score(
                self.episodes.run(self.primitive.movement(params), self.xyz))
        return answer

    def evaluate_batch(self, batch):
        """(l_star, hit) of each vector of a generation: replayed, then one batch of episodes."""
        answers = []
        for params in batch:
            answer = self.replay(params)
            if answer is None:
                break
            answers.append(answer)
        rest = batch[len(answers):]
        if rest:
            results = self.episodes.run_batch([self.primitive.movement(p) for p in rest],
                                              self.xyz)
            answers += [self.evaluations.score(r) for r in results]
        return answers

    def record(self, evaluation: Evaluation) -> None:
        """Log an evaluation (unless replayed) and pass it on."""
        self.evaluations.write(evaluation.number, {
            'target': list(self.xyz), 'params': evaluation.params,
            'l_star': evaluation.l_star, 'hit': evaluation.hit, 'wall_s': evaluation.wall_s,
            'backend': self.settings['backend'],
            'control_period': self.settings['control_period']})
        if self._on_evaluation:
            self._on_evaluation(evaluation)


def _evaluation(record) -> Evaluation:
    return Evaluation(record['evaluation'], record['params'], record['l_star'], record['hit'],
                      record.get('wall_s', 0.0))
