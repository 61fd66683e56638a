"""
The JSON-lines evaluation log of a search: settings first, then one line per evaluation.

Line 1 is {"settings": {...}}: target, backend, control period, budget, optimiser and its
version, everything the search asks for; a resumed search must match it. Each further line
is one evaluation, numbered from 1, with its `provenance`: the plant and controller that
produced it, as they reported it (whip_common.episodes), so that a log never mixes
evaluations of different plants. Every line is strict JSON: an L* that is not finite is
written as null, with the reason beside it. Lines are flushed one by one, so a killed
search loses at most the line being written (and a torn last line is reported, not trusted).
"""
import json
import math
import os
from pathlib import Path

import nlopt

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


def read_log(path):
    """
    Read a log: (settings or None, evaluation records); LogError for a damaged one.

    Logs written before the settings line existed (format 1) give settings None.
    """
    path = Path(path)
    if not path.is_file():
        raise LogError(f'{path}: no such log file')
    settings, records = None, []
    lines = path.read_text().splitlines()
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
        _rewrite(path, settings, records)
    return records


def _rewrite(path: Path, settings: dict, records: list) -> None:
    """Replace a log by `settings` and `records`, atomically."""
    temporary = path.with_name(path.name + '.rewrite')
    with open(temporary, 'w', encoding='utf-8') as stream:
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
    """Appends strict-JSON lines, flushed at once so a crash loses none already written."""

    def __init__(self, path, settings: dict = None, append: bool = False):
        """Open `path`: a new log (its settings line first) or, with `append`, an old one."""
        self.path = Path(path)
        if not append and self.path.exists() and self.path.stat().st_size:
            raise LogError(f'{self.path} exists already: resume it, or choose another log')
        self._file = open(self.path, 'a', encoding='utf-8')
        if not append and settings is not None:
            self.write({'settings': settings})

    def write(self, record: dict) -> None:
        """Append one record (an L* that is not finite becomes null with a reason)."""
        self._file.write(json.dumps(_strict(record), allow_nan=False) + '\n')
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        self._file.close()
