"""A search of one target over any episode runner, logged evaluation by evaluation."""
import dataclasses
import os
import time
from dataclasses import dataclass
from pathlib import Path

from whip_common.output import runs_directory
from whip_common.study import TIMESTEP

from .evaluation_log import EvaluationLog, LogError, read_log, search_settings
from .primitives import DEFAULT_PRIMITIVE, primitive as primitive_named
from .search import (DEFAULT_OPTIMISER, MAX_BUDGET, MAX_EVALUATIONS, OPTIMISERS, STOCHASTIC,
                     Evaluation, SearchResult, best_of, optimise)
from .targets import target_position

MAX_SEED = 2**31 - 1


def default_log_path(target, directory=None) -> Path:
    """A new log's path: target, date, time, pid and a counter, in `directory` or runs/."""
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
        if self.optimiser not in OPTIMISERS:
            raise ValueError(f'unknown optimiser {self.optimiser!r}: use one of '
                             f'{", ".join(OPTIMISERS)}')
        primitive_named(self.primitive)
        if not 1 <= self.seed <= MAX_SEED:
            raise ValueError(f'seed must be in 1..{MAX_SEED}, got {self.seed}')
        return self

    @property
    def logged_seed(self):
        """The seed as the log records it: None for DIRECT-L, which has none."""
        return self.seed if self.optimiser in STOCHASTIC else None


def run_search(run_episode, target, max_evaluations: int = MAX_EVALUATIONS, log_path=None,
               on_evaluation=None, should_stop=None, backend: str = 'inprocess',
               control_period: float = None, resume: bool = False,
               spec: SearchSpec = SearchSpec(), run_batch=None) -> SearchResult:
    """Search movements for `target` (1-6 or xyz), logging every evaluation.

    `run_episode(movement, xyz)` returns an EpisodeResult; `run_batch(movements, xyz)`, if
    given, a list of them for a CMA-ES generation (in order, from a worker pool). With
    `resume`, the log of an interrupted search with the same settings is continued: every
    search is deterministic for its seed, so its logged evaluations are fed back to the
    optimiser without simulating them again, and the search goes on from where it stopped;
    the result equals an uninterrupted run's.
    """
    if not 1 <= max_evaluations <= MAX_BUDGET:
        raise ValueError(f'max_evaluations must be in 1..{MAX_BUDGET}, got {max_evaluations}')
    spec.check()
    primitive = primitive_named(spec.primitive)
    xyz = target_position(target)
    log_path = Path(log_path or default_log_path(target))
    if log_path.is_dir():
        raise ValueError(f'{log_path} is a directory, not a log file')
    settings = search_settings(xyz, backend, control_period or TIMESTEP, max_evaluations,
                               spec.optimiser, spec.logged_seed, spec.primitive)
    logged = _resumable(log_path, settings) if resume else []
    if logged and (logged[-1]['hit'] or len(logged) >= max_evaluations):
        best = best_of([_evaluation(r) for r in logged], 0.0)
        raise SearchFinished(log_path, best)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    log = EvaluationLog(log_path, settings, append=resume and log_path.exists())

    def replay(params):
        """The logged (l_star, hit) of the next evaluation, or None past the log's end."""
        if len(replayed) >= len(logged):
            return None
        record = logged[len(replayed)]
        if record['params'] != params:
            raise LogError(f'{log_path}: evaluation {record["evaluation"]} differs from '
                           'what the search asks now; the log is not of this search')
        replayed.append(record)
        return record['l_star'], record['hit']

    def evaluate(params):
        answer = replay(params)
        if answer is None:
            result = run_episode(primitive.movement(params), xyz)
            answer = result.l_star, result.hit
        return answer

    def evaluate_batch(batch):
        answers = []
        for params in batch:
            answer = replay(params)
            if answer is None:
                break
            answers.append(answer)
        rest = batch[len(answers):]
        if rest:
            results = run_batch([primitive.movement(p) for p in rest], xyz)
            answers += [(r.l_star, r.hit) for r in results]
        return answers

    def record(evaluation):
        if evaluation.number > len(logged):
            log.write({'evaluation': evaluation.number, 'target': list(xyz),
                       'params': evaluation.params, 'l_star': evaluation.l_star,
                       'hit': evaluation.hit, 'wall_s': evaluation.wall_s,
                       'backend': backend, 'control_period': settings['control_period']})
        if on_evaluation:
            on_evaluation(evaluation)

    replayed = []
    try:
        result = optimise(evaluate, spec.optimiser, spec.seed, primitive.lower,
                          primitive.upper, max_evaluations, on_evaluation=record,
                          should_stop=should_stop,
                          evaluate_batch=evaluate_batch if run_batch else None)
    finally:
        log.close()
    return dataclasses.replace(result, replayed=len(replayed))


class SearchFinished(Exception):
    """A resumed log holds a finished search (a hit, or the whole budget): nothing to do."""

    def __init__(self, log_path, result: SearchResult):
        """The finished search of `log_path` and its best evaluation."""
        super().__init__(f'{log_path} holds a finished search: {result.evaluations} '
                         f'evaluations, {"hit" if result.hit else "no hit"}')
        self.result = result


def _resumable(log_path: Path, settings: dict) -> list:
    """The evaluations of a log to resume; LogError if it was made with other settings."""
    if not log_path.exists():
        return []
    logged_settings, records = read_log(log_path)
    if logged_settings != settings:
        changed = sorted(k for k in set(settings) | set(logged_settings or {})
                         if (logged_settings or {}).get(k) != settings.get(k))
        raise LogError(f'{log_path} was made with other settings ({", ".join(changed)} '
                       'differ): resume it with the settings it records, or start a new log')
    return records


def _evaluation(record) -> Evaluation:
    return Evaluation(record['evaluation'], record['params'], record['l_star'], record['hit'],
                      record.get('wall_s', 0.0))


def search_in_process(target, max_evaluations: int = MAX_EVALUATIONS, log_path=None,
                      on_evaluation=None, control_period: float = None,
                      should_stop=None, resume: bool = False,
                      spec: SearchSpec = SearchSpec(), workers: int = 1) -> SearchResult:
    """run_search over an in-process EpisodeRunner, or over `workers` processes.

    With more than one worker a CMA-ES generation is spread over a pool of episode
    processes; the result is the serial one (the searches are serial by construction).
    """
    from .episode import EpisodeRunner
    runner = EpisodeRunner(control_period=control_period)
    if workers <= 1 or spec.optimiser != 'cma-es':
        return run_search(runner.run, target, max_evaluations, log_path, on_evaluation,
                          should_stop, 'inprocess', control_period, resume, spec)
    from .workers import EpisodePool
    with EpisodePool(workers, control_period) as pool:
        return run_search(runner.run, target, max_evaluations, log_path, on_evaluation,
                          should_stop, 'inprocess', control_period, resume, spec,
                          run_batch=lambda movements, xyz: pool.map(
                              [(m, xyz) for m in movements]))
