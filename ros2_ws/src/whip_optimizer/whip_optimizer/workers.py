"""
Independent episodes on a pool of worker processes, each with its own plant.

Episodes are deterministic and share nothing, so a pool gives the results of a serial
run, in order; only the wall time changes.
"""
from collections import deque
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


def _start_simulation_worker():
    from whip_common.processes import die_with_parent
    die_with_parent()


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


class SimulationPool:
    """
    Independent simulations over `workers` processes, their results in order.

    `imap(function, jobs, should_stop)` yields function(*job) for a module-level function
    (e.g. sweeps.Simulator's probes on any whip model), keeping at most one job on each
    worker: a stop leaves at most one episode running on each, finished and dropped. A
    worker that dies raises BrokenProcessPool in the caller rather than leaving it waiting.
    """

    STOP_POLL_S = 0.05              # how often a wait for a result asks should_stop

    def __init__(self, workers: int):
        """Start `workers` processes (spawned: no MuJoCo state crosses a fork)."""
        from concurrent.futures import ProcessPoolExecutor
        self.workers = workers
        self._executor = ProcessPoolExecutor(workers, initializer=_start_simulation_worker,
                                             mp_context=multiprocessing.get_context('spawn'))

    def imap(self, function, jobs, should_stop=None):
        """Yield function(*job) of each job in order; stop yielding once should_stop()."""
        from concurrent.futures import wait
        stop = should_stop or (lambda: False)
        waiting, running = deque(jobs), deque()
        while waiting or running:
            if stop():          # nothing more after a stop, not even a result already done
                return
            while waiting and len(running) < self.workers:
                running.append(self._executor.submit(function, *waiting.popleft()))
            while not running[0].done():
                if stop():
                    return
                wait([running[0]], timeout=self.STOP_POLL_S)
            yield running.popleft().result()

    def close(self) -> None:
        """End the workers (an episode a stop left running finishes, unwaited for)."""
        self._executor.shutdown(wait=False, cancel_futures=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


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
