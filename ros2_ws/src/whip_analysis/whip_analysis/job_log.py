"""
Worker jobs' results kept in a log, so that a report written again runs none of them.

A job log is JSON lines, one `{"job": ..., "result": ...}` per job, the job as given to the
worker (JSON: tuples become lists). Only the jobs not in the log are run, and their
results are appended; a report made from the logs alone therefore simulates nothing.
"""
import json
from pathlib import Path

from whip_search.evaluation_log import log_exists, log_text, unpacked

CHUNK = 16                     # jobs run between two writes of the log


def _key(job) -> str:
    return json.dumps(job, sort_keys=True)


def read_job_log(path: Path) -> dict:
    """Return {job key: result} of a job log (empty if there is none)."""
    if not log_exists(path):
        return {}
    found = {}
    for line in log_text(path).splitlines():
        if line.strip():
            record = json.loads(line)
            found[_key(record['job'])] = record['result']
    return found


def logged_results(path, run, function, jobs) -> list:
    """
    Return [function's result per job]: read from the log at `path`, else run and logged.

    `run(function, jobs)` runs the missing jobs (a Pool's `run`).
    """
    path, jobs = Path(path), [json.loads(_key(job)) for job in jobs]
    found = read_job_log(path)
    missing = [job for job in jobs if _key(job) not in found]
    if not missing:
        return [found[_key(job)] for job in jobs]
    path.parent.mkdir(parents=True, exist_ok=True)
    unpacked(path)
    for first in range(0, len(missing), CHUNK):     # logged a chunk at a time: resumable
        chunk = missing[first:first + CHUNK]
        with path.open('a') as log:
            for job, result in zip(chunk, run(function, chunk)):
                result = json.loads(json.dumps(result))
                found[_key(job)] = result
                log.write(json.dumps({'job': job, 'result': result}) + '\n')
    return [found[_key(job)] for job in jobs]
