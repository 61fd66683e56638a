"""
Independent jobs as Ray tasks: on a local Ray started here, or on a running cluster.

`task_map(workers, address)` yields `map(function, jobs)`, the results in the jobs' order,
so that a study gives the same output on one machine or many. `function` must be a
module-level function of an installed package (the workers import it); each worker keeps
what it builds between jobs (a plant, a model) in its module's globals.

With one worker and no address the jobs run in this process: a serial run needs no Ray.
"""
from contextlib import contextmanager
import logging
import os

LOCAL_ADDRESS = '127.0.0.1'     # a local Ray listens on loopback only


@contextmanager
def task_map(workers: int = None, address: str = None):
    """Yield map(function, jobs) -> [function(job)] over Ray (see the module's docstring)."""
    workers = workers or os.cpu_count() or 1
    if workers == 1 and not address:
        yield lambda function, jobs: [function(job) for job in jobs]
        return
    import ray
    options = {'include_dashboard': False, 'log_to_driver': False,
               'logging_level': logging.WARNING, 'configure_logging': True}
    if address:
        ray.init(address=address, **options)
    else:
        ray.init(num_cpus=workers, _node_ip_address=LOCAL_ADDRESS, **options)
    try:
        remote = ray.remote(_call)

        def run(function, jobs):
            return ray.get([remote.remote(function, job) for job in jobs])
        yield run
    finally:
        ray.shutdown()


def _call(function, job):
    return function(job)


def cluster_cpus() -> int:
    """Return the CPUs of the Ray cluster this process is connected to (1 without Ray)."""
    import ray
    return int(ray.cluster_resources().get('CPU', 1)) if ray.is_initialized() else 1


class TaskPool:
    """EpisodePool's `starmap_runner` over a task map: `function(runner, job)` per job."""

    def __init__(self, run, workers: int):
        """Run jobs with `run` (a task_map's map) on `workers` CPUs."""
        self._run, self.workers = run, workers

    def starmap_runner(self, function, jobs) -> list:
        """Return [function(runner, job)]: each worker keeps an in-process EpisodeRunner."""
        return self._run(_runner_job, [(function, job) for job in jobs])


_runner = None


def _runner_job(item):
    global _runner
    function, job = item
    if _runner is None:
        from .episode import EpisodeRunner
        _runner = EpisodeRunner()
    return function(_runner, job)
