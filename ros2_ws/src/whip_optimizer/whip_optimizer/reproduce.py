"""A DIRECT-L search of one target over any episode runner, logged evaluation by evaluation."""
import os
import time
from pathlib import Path

from whip_common.movement import Movement
from whip_common.output import runs_directory

from .search import MAX_EVALUATIONS, EvaluationLog, SearchResult, direct_l
from .targets import target_position


def default_log_path(target, directory=None) -> Path:
    """A new log's path: target, date, time, pid and a counter, in `directory` or runs/."""
    name = f'target{target}' if isinstance(target, int) else 'target-xyz'
    stamp = f'{time.strftime("%Y%m%d-%H%M%S")}-{os.getpid()}-{time.time_ns() % 10**6:06d}'
    return Path(directory or runs_directory()) / f'{name}-{stamp}.jsonl'


def run_search(run_episode, target, max_evaluations: int = MAX_EVALUATIONS, log_path=None,
               on_evaluation=None, should_stop=None) -> SearchResult:
    """Search movements for `target` (1-6 or xyz).

    `run_episode(movement, xyz)` returns an EpisodeResult. Every evaluation is appended to
    a JSON-lines log.
    """
    xyz = target_position(target)
    log_path = Path(log_path or default_log_path(target))
    log_path.parent.mkdir(parents=True, exist_ok=True)
    log = EvaluationLog(log_path)

    def evaluate(params):
        result = run_episode(Movement.from_params(params), xyz)
        return result.l_star, result.hit

    def record(evaluation):
        log.write({'evaluation': evaluation.number, 'target': list(xyz),
                   'params': evaluation.params, 'l_star': evaluation.l_star,
                   'hit': evaluation.hit, 'wall_s': evaluation.wall_s})
        if on_evaluation:
            on_evaluation(evaluation)

    try:
        return direct_l(evaluate, max_evaluations=max_evaluations, on_evaluation=record,
                        should_stop=should_stop)
    finally:
        log.close()


def search_in_process(target, max_evaluations: int = MAX_EVALUATIONS, log_path=None,
                      on_evaluation=None, control_period: float = None,
                      should_stop=None) -> SearchResult:
    """run_search over an in-process EpisodeRunner."""
    from .episode import EpisodeRunner
    runner = EpisodeRunner(control_period=control_period)
    return run_search(runner.run, target, max_evaluations, log_path, on_evaluation,
                      should_stop)
