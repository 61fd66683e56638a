"""
The JSON-lines evaluation log of a search: settings first, then one line per evaluation.

Line 1 is {"settings": {...}}: target, backend, control period, budget, optimiser and its
version, everything the search asks for; a resumed search must match it. Each further line
is one evaluation, numbered from 1, with its `provenance`: the plant and controller that
produced it, as they reported it (whip_common.episodes), so that a log never mixes
evaluations of different plants. Every line is strict JSON: an L* that is not finite is
written as null, with the reason beside it. Lines are flushed one by one, so a killed
search loses at most the line being written (and a torn last line is reported, not trusted).

A finished log may be kept gzipped beside where it was written, as LOG.jsonl.gz (a study
compresses its logs when it ends, `compress_logs`): every reader takes either form by the
log's own name (`log_file`, `read_log`), and a resumed one is unpacked before it is
appended to.
"""
import gzip
import json
import math
import os
from pathlib import Path
import shutil

import nlopt
from whip_common.output import open_file

from .search import optimiser_named

LOG_FORMAT = 3


def search_settings(target_xyz, backend: str, control_period: float, budget: int,
                    optimiser: str = 'direct-l', seed: int = None, primitive: str = 'single',
                    start=None, step: float = None) -> dict:
    """
    Return what a search's evaluations depend on, as its log's first line records it.

    The study's search (DIRECT-L, single primitive) has no seed or primitive key; a
    CMA-ES search from a given movement records its `start` and `step`.
    """
    entry = optimiser_named(optimiser)
    settings = {'format': LOG_FORMAT, 'target': [float(v) for v in target_xyz],
                'backend': backend, 'control_period': float(control_period),
                'max_evaluations': int(budget), 'optimiser': entry.library,
                'nlopt': f'{nlopt.version_major()}.{nlopt.version_minor()}.'
                         f'{nlopt.version_bugfix()}', **entry.versions()}
    if seed is not None:
        settings['seed'] = int(seed)
    if primitive != 'single':
        settings['primitive'] = primitive
    if start is not None:
        settings['start'] = [float(v) for v in start]
    if step is not None:
        settings['step'] = float(step)
    return settings


class LogError(ValueError):
    """A log that cannot be read or resumed, with the reason."""


GZIPPED = '.gz'


def log_file(path):
    """Return the file that holds the log `path` (itself, or PATH.gz), or None."""
    path = Path(path)
    if path.is_file():
        return path
    packed = path.with_name(path.name + GZIPPED)
    return packed if packed.is_file() else None


def log_exists(path) -> bool:
    """Return whether the log `path` is kept, plain or gzipped."""
    return log_file(path) is not None


def log_text(path) -> str:
    """Return the text of the log `path`, plain or gzipped; LogError if there is none."""
    found = log_file(path)
    if found is None:
        raise LogError(f'{path}: no such log file')
    if found.suffix == GZIPPED:
        with open_file(found, 'rb') as raw, gzip.GzipFile(fileobj=raw) as stream:
            return stream.read().decode('utf-8')
    with open_file(found) as stream:
        return stream.read()


def unpacked(path) -> Path:
    """Return the log `path`, plain, to append to: a gzipped one is unpacked first."""
    path = Path(path)
    found = log_file(path)
    if found is not None and found != path:
        with open_file(found, 'rb') as raw, gzip.GzipFile(fileobj=raw) as packed, \
                open_file(path, 'wb') as plain:
            shutil.copyfileobj(packed, plain)
        found.unlink()
    return path


def compress_logs(directory) -> int:
    """
    Gzip every plain `*.jsonl` below `directory` into `NAME.jsonl.gz`; return how many.

    The same log gives the same bytes (no time or name in the gzip header), so a log
    written again is no change to the repository.
    """
    count = 0
    for path in sorted(Path(directory).rglob('*.jsonl')):
        packed = path.with_name(path.name + GZIPPED)
        with open_file(path, 'rb') as plain, open_file(packed, 'wb') as raw, \
                gzip.GzipFile(filename='', mode='wb', fileobj=raw, compresslevel=9,
                              mtime=0) as stream:
            shutil.copyfileobj(plain, stream)
        path.unlink()
        count += 1
    return count


def logs_in(directory, pattern: str = '*') -> list:
    """Return the logs `pattern.jsonl` in `directory` by their own names, plain or gzipped."""
    directory = Path(directory)
    names = {p.name for p in directory.glob(f'{pattern}.jsonl')} | {
        p.name[:-len(GZIPPED)] for p in directory.glob(f'{pattern}.jsonl{GZIPPED}')}
    return [directory / name for name in sorted(names)]


def read_log(path):
    """
    Read a log: (settings or None, evaluation records); LogError for a damaged one.

    Logs written before the settings line existed (format 1) give settings None.
    """
    path = Path(path)
    settings, records = None, []
    lines = log_text(path).splitlines()
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            record = json.loads(line)
        except json.JSONDecodeError:
            where = 'its last line is cut off (a search killed while writing?)' \
                if number == len(lines) else f'line {number} is not JSON'
            raise LogError(f'{path}: {where}') from None
        if 'settings' in record:
            settings = record['settings']
        else:
            if record.get('l_star') is None:
                record['l_star'] = math.inf
            records.append(record)
    numbers = [r.get('evaluation') for r in records]
    if numbers != list(range(1, len(records) + 1)):
        raise LogError(f'{path}: evaluations are not numbered 1..{len(records)}')
    return settings, records


def resumable_records(path, settings: dict) -> list:
    """
    Return the evaluations of a log to resume with `settings`; LogError if it cannot be.

    The log's settings must be these, but a smaller budget (the search is extended: a
    budget only cuts a search short; the log is rewritten with the new budget).
    """
    path = Path(path)
    logged, records = read_log(path)
    logged = dict(logged or {})
    extended = logged.get('max_evaluations', 0) < settings['max_evaluations'] and \
        not (records and records[-1]['hit'])
    compare = {**logged, 'max_evaluations': settings['max_evaluations']} if extended else logged
    if compare != settings:
        changed = sorted(k for k in set(settings) | set(compare)
                         if compare.get(k) != settings.get(k))
        raise LogError(f'{path} was made with other settings ({", ".join(changed)} differ): '
                       'resume it with the settings it records, or start a new log')
    kinds = {json.dumps(r.get('provenance'), sort_keys=True) for r in records}
    if len(kinds) > 1 or (records and records[0].get('provenance') is None):
        raise LogError(f'{path} mixes evaluations of different plants or controllers (or '
                       'does not record them): it cannot be resumed')
    if extended:
        _rewrite(unpacked(path), settings, records)
    return records


def _rewrite(path: Path, settings: dict, records: list) -> None:
    """Replace a log by `settings` and `records`, atomically."""
    temporary = path.with_name(path.name + '.rewrite')
    if os.path.lexists(temporary):          # a stale one, or a link left there: not ours
        os.unlink(temporary)
    with open_file(temporary, 'x') as stream:
        stream.write(json.dumps({'settings': settings}, allow_nan=False) + '\n')
        for record in records:
            stream.write(json.dumps(_strict(record), allow_nan=False) + '\n')
    os.replace(temporary, path)


def _strict(record: dict) -> dict:
    """Return a record as strict JSON: an L* that is not finite becomes null with a reason."""
    l_star = record.get('l_star')
    if l_star is not None and not math.isfinite(l_star):
        return {**record, 'l_star': None,
                'l_star_reason': f'not finite ({l_star}): no finite distance was seen'}
    return record


class EvaluationLog:
    """
    Appends strict-JSON lines, flushed at once so a crash loses none already written.

    An old log is opened at its first new line: one resumed only to be replayed (a
    finished search read again) is left as it is, gzipped or not.
    """

    def __init__(self, path, settings: dict = None, append: bool = False):
        """Open `path`: a new log (its settings line first) or, with `append`, an old one."""
        self.path = Path(path)
        if not append and log_exists(self.path) and log_file(self.path).stat().st_size:
            raise LogError(f'{self.path} exists already: resume it, or choose another log')
        self._file = None
        if not append:
            self._open()
            if settings is not None:
                self.write({'settings': settings})

    def _open(self) -> None:
        self._file = open_file(unpacked(self.path), 'a')

    def write(self, record: dict) -> None:
        """Append one record (an L* that is not finite becomes null with a reason)."""
        if self._file is None:
            self._open()
        self._file.write(json.dumps(_strict(record), allow_nan=False) + '\n')
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        if self._file is not None:
            self._file.close()
