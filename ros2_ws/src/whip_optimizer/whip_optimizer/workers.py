"""
Independent episodes on a pool of worker processes, each with its own plant.

Episodes are deterministic and share nothing, so a pool gives the results of a serial
run, in order; only the wall time changes.
"""
from contextlib import contextmanager
import multiprocessing
import os

from whip_common.movement import Movement

from .target_search import PooledEpisodes

_runner = None


def _start_worker(runner_options):
    global _runner
    from whip_common.processes import die_with_parent

    from .episode import EpisodeRunner
    die_with_parent()          # a killed search leaves no workers running on
    _runner = EpisodeRunner(**runner_options)


def _run_job(job):
    movement, xyz = job
    if not isinstance(movement, Movement):
        movement = Movement.from_params(movement)
    return _runner.run(movement, xyz)


def _call_job(job):
    function, argument = job
    return function(_runner, argument)


class EpisodePool:
    """
    `map(jobs)`: [(movement or 9 params, xyz)] -> [EpisodeResult], over `workers` processes.

    Each worker runs an EpisodeRunner(**runner_options) (control period, whip ...).
    """

    def __init__(self, workers: int = None, control_period: float = None, **runner_options):
        self.workers = workers or os.cpu_count() or 1
        context = multiprocessing.get_context('spawn')    # no MuJoCo state crosses a fork
        self._pool = context.Pool(self.workers, initializer=_start_worker,
                                  initargs=({'control_period': control_period,
                                             **runner_options},))

    def run_all(self, jobs):
        return self._pool.map(_run_job, list(jobs), chunksize=1)

    def starmap_runner(self, function, arguments):
        """[function(runner, argument)] for module-level `function`, e.g. a whole search."""
        return self._pool.map(_call_job, [(function, a) for a in arguments], chunksize=1)

    def close(self):
        self._pool.close()
        self._pool.join()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._pool.terminate() if exc[0] else self.close()


@contextmanager
def in_process_episodes(control_period: float = None, workers: int = 1, **runner_options):
    """
    Return an in-process episode runner; with `workers` > 1 its batches go to a process pool.

    `runner_options` are EpisodeRunner's (duration, whip, command_delay_ticks ...).
    """
    from .episode import EpisodeRunner
    runner = EpisodeRunner(control_period=control_period, **runner_options)
    if workers <= 1:
        yield runner
        return
    with EpisodePool(workers, control_period, **runner_options) as pool:
        yield PooledEpisodes(runner, pool)
