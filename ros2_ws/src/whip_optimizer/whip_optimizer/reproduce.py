"""A DIRECT-L search of one target over any episode runner, logged evaluation by evaluation."""
import dataclasses
import os
import time
from pathlib import Path

from whip_common.movement import Movement
from whip_common.output import runs_directory
from whip_common.study import TIMESTEP

from .evaluation_log import EvaluationLog, LogError, read_log, search_settings
from .search import (MAX_BUDGET, MAX_EVALUATIONS, Evaluation, SearchResult, best_of,
                     direct_l)
from .targets import target_position


def default_log_path(target, directory=None) -> Path:
    """A new log's path: target, date, time, pid and a counter, in `directory` or runs/."""
    name = f'target{target}' if isinstance(target, int) else 'target-xyz'
    stamp = f'{time.strftime("%Y%m%d-%H%M%S")}-{os.getpid()}-{time.time_ns() % 10**6:06d}'
    return Path(directory or runs_directory()) / f'{name}-{stamp}.jsonl'


def run_search(run_episode, target, max_evaluations: int = MAX_EVALUATIONS, log_path=None,
               on_evaluation=None, should_stop=None, backend: str = 'inprocess',
               control_period: float = None, resume: bool = False) -> SearchResult:
    """Search movements for `target` (1-6 or xyz), logging every evaluation.

    `run_episode(movement, xyz)` returns an EpisodeResult. With `resume`, the log of an
    interrupted search with the same settings is continued: DIRECT-L is deterministic, so
    its logged evaluations are fed back to NLopt without simulating them again, and the
    search goes on from where it stopped; the result equals an uninterrupted run's.
    """
    if not 1 <= max_evaluations <= MAX_BUDGET:
        raise ValueError(f'max_evaluations must be in 1..{MAX_BUDGET}, got {max_evaluations}')
    xyz = target_position(target)
    log_path = Path(log_path or default_log_path(target))
    if log_path.is_dir():
        raise ValueError(f'{log_path} is a directory, not a log file')
    settings = search_settings(xyz, backend, control_period or TIMESTEP, max_evaluations)
    logged = _resumable(log_path, settings) if resume else []
    if logged and (logged[-1]['hit'] or len(logged) >= max_evaluations):
        best = best_of([_evaluation(r) for r in logged], 0.0)
        raise SearchFinished(log_path, best)
    log_path.parent.mkdir(parents=True, exist_ok=True)
    log = EvaluationLog(log_path, settings, append=resume and log_path.exists())

    def evaluate(params):
        if len(replayed) < len(logged):            # a logged evaluation: no episode
            record = logged[len(replayed)]
            if record['params'] != params:
                raise LogError(f'{log_path}: evaluation {record["evaluation"]} differs from '
                               'what the search asks now; the log is not of this search')
            replayed.append(record)
            return record['l_star'], record['hit']
        result = run_episode(Movement.from_params(params), xyz)
        return result.l_star, result.hit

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
        result = direct_l(evaluate, max_evaluations=max_evaluations, on_evaluation=record,
                          should_stop=should_stop)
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
                      should_stop=None, resume: bool = False) -> SearchResult:
    """run_search over an in-process EpisodeRunner."""
    from .episode import EpisodeRunner
    runner = EpisodeRunner(control_period=control_period)
    return run_search(runner.run, target, max_evaluations, log_path, on_evaluation,
                      should_stop, 'inprocess', control_period, resume)
