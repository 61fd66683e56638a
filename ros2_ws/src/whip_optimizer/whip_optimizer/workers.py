"""Independent episodes on a pool of worker processes, each with its own plant.

Episodes are deterministic and share nothing, so a pool gives the results of a serial
run, in order; only the wall time changes.
"""
import multiprocessing
import os

from whip_common.movement import Movement

_runner = None


def _start_worker(control_period):
    global _runner
    from whip_common.processes import die_with_parent
    from .episode import EpisodeRunner
    die_with_parent()          # a killed search leaves no workers running on
    _runner = EpisodeRunner(control_period=control_period)


def _run_job(job):
    movement, xyz = job
    if not isinstance(movement, Movement):
        movement = Movement.from_params(movement)
    return _runner.run(movement, xyz)


def _call_job(job):
    function, argument = job
    return function(_runner, argument)


class EpisodePool:
    """`map(jobs)`: [(movement or 9 params, xyz)] -> [EpisodeResult], over `workers` processes."""

    def __init__(self, workers: int = None, control_period: float = None):
        self.workers = workers or os.cpu_count() or 1
        context = multiprocessing.get_context('spawn')    # no MuJoCo state crosses a fork
        self._pool = context.Pool(self.workers, initializer=_start_worker,
                                  initargs=(control_period,))

    def map(self, jobs):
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
