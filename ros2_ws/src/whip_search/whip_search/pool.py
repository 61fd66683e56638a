"""
Jobs side by side: worker processes here, Ray tasks on a cluster, or this process alone.

`Pool(workers, address)` runs `function(job)` for each job, `function` a module-level
function of an installed package (the workers import it), and gives the results in the
jobs' order whatever runs them: episodes are deterministic and share nothing, so a study
gives the output of a serial run on one core, two, or a cluster.

- `workers` 1 and no `address`: in this process; nothing is started.
- `workers` > 1: that many spawned processes on this machine (no MuJoCo state crosses a
  fork; each dies with its parent). A worker that dies raises BrokenProcessPool in the
  caller rather than leaving it waiting for a result that never comes.
- `address` (HOST:PORT of `ray start --head`): Ray tasks on that cluster, as many at a time
  as it has CPUs; `workers` is then ignored.

`run` returns [function(job)]; `stream` yields them one by one, keeping at most as many
jobs running as there are workers, and after `should_stop()` yields nothing more, not even
a result already done: a stop leaves at most one job running on each worker, finished and
dropped. A worker keeps what it builds
between jobs (a plant, a model) in its module's globals; `episode_runner(options)` is the
EpisodeRunner of a set of options in this process, built once.
"""
from collections import deque
from contextlib import contextmanager
import logging
import multiprocessing

STOP_POLL_S = 0.05              # how often a wait for a result asks should_stop
_runners = {}                   # this process's EpisodeRunners, by their options


def episode_runner(options: tuple = ()):
    """Return this process's EpisodeRunner of `options` (sorted (name, value) pairs)."""
    runner = _runners.get(options)
    if runner is None:
        from .episode import EpisodeRunner
        runner = _runners[options] = EpisodeRunner(**dict(options))
    return runner


def run_episode(job):
    """Worker job: (runner options, movement, xyz) -> the EpisodeResult."""
    from whip_common.movement import Movement
    options, movement, xyz = job
    if not isinstance(movement, Movement):
        movement = Movement.from_params(movement)
    return episode_runner(options).run(movement, xyz)


def runner_options(**options) -> tuple:
    """Return EpisodeRunner options as `episode_runner` and `run_episode` take them."""
    return tuple(sorted((k, v) for k, v in options.items() if v is not None))


class Pool:
    """`run` and `stream` of function(job) over this process, local processes or Ray."""

    def __init__(self, workers: int = 1, address: str = None):
        """Start `workers` processes, or connect to the Ray cluster at `address`."""
        self.address = address
        self._executor = None
        if address:
            self.workers = _connect_ray(address)
        elif workers > 1:
            from concurrent.futures import ProcessPoolExecutor
            self.workers = workers
            self._executor = ProcessPoolExecutor(
                workers, initializer=_start_worker,
                mp_context=multiprocessing.get_context('spawn'))
        else:
            self.workers = 1

    def run(self, function, jobs) -> list:
        """Return [function(job) for job in jobs], run side by side."""
        return list(self.stream(function, jobs))

    def stream(self, function, jobs, should_stop=None):
        """Yield function(job) of each job in order; yield no more once should_stop()."""
        stop = should_stop or (lambda: False)
        if self._executor is None and not self.address:
            for job in jobs:
                if stop():
                    return
                yield function(job)
            return
        submit, ready, result = self._backend(function)
        waiting, running = deque(jobs), deque()
        while waiting or running:
            if stop():
                return
            while waiting and len(running) < self.workers:
                running.append(submit(waiting.popleft()))
            while not ready(running[0]):
                if stop():
                    return
            yield result(running.popleft())

    def _backend(self, function):
        """Return submit(job), ready(handle) (waits up to STOP_POLL_S), result(handle)."""
        if self.address:
            import ray
            remote = ray.remote(_call)
            return (lambda job: remote.remote(function, job),
                    lambda ref: bool(ray.wait([ref], timeout=STOP_POLL_S)[0]), ray.get)
        from concurrent.futures import wait
        return (lambda job: self._executor.submit(function, job),
                lambda future: bool(wait([future], timeout=STOP_POLL_S).done),
                lambda future: future.result())

    def close(self) -> None:
        """End the workers (a job a stop left running finishes, unwaited for)."""
        if self._executor is not None:
            self._executor.shutdown(wait=False, cancel_futures=True)
        if self.address:
            import ray
            ray.shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _start_worker():
    from whip_common.processes import die_with_parent
    die_with_parent()          # a killed study leaves no workers running on


def _connect_ray(address: str) -> int:
    """Connect to the cluster at `address`; return its CPUs."""
    import ray
    ray.init(address=address, include_dashboard=False, log_to_driver=False,
             logging_level=logging.WARNING, configure_logging=True)
    return max(int(ray.cluster_resources().get('CPU', 1)), 1)


def _call(function, job):
    return function(job)


@contextmanager
def in_process_episodes(control_period: float = None, workers: int = 1, **options):
    """
    Return an in-process episode runner; with `workers` > 1 its batches go to a Pool.

    `options` are EpisodeRunner's (duration, whip, command_delay_ticks ...).
    """
    from .episode import EpisodeRunner
    from .target_search import PooledEpisodes
    runner = EpisodeRunner(control_period=control_period, **options)
    if workers <= 1:
        yield runner
        return
    key = runner_options(control_period=control_period, **options)
    with Pool(workers) as pool:
        yield PooledEpisodes(runner, lambda jobs: pool.run(
            run_episode, [(key, movement, xyz) for movement, xyz in jobs]))
