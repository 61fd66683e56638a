"""The JSON-lines evaluation log of a search: settings first, then one line per evaluation.

Line 1 is {"settings": {...}}: target, backend, control period, budget, model and optimiser
versions, everything a search's results depend on; a resumed search must match it. Each
further line is one evaluation, numbered from 1, with the backend and control period that
produced it. Every line is strict JSON: an L* that is not finite is written as null, with
the reason beside it. Lines are flushed one by one, so a killed search loses at most the
line being written (and a torn last line is reported, not trusted).
"""
import hashlib
import json
import math
from pathlib import Path

import mujoco
import nlopt
from whip_sim.model import build_mjcf

LOG_FORMAT = 2
OPTIMISER_NAMES = {'direct-l': 'NLopt GN_DIRECT_L', 'crs2-lm': 'NLopt GN_CRS2_LM',
                   'cma-es': 'pycma CMA-ES'}


def search_settings(target_xyz, backend: str, control_period: float, budget: int,
                    optimiser: str = 'direct-l', seed: int = None,
                    primitive: str = 'single') -> dict:
    """What a search's evaluations depend on, as its log's first line records it.

    The study's search (DIRECT-L, single primitive) has no seed or primitive key, so its
    logs read as they did before the other searches existed.
    """
    model = hashlib.sha256(build_mjcf().encode()).hexdigest()[:16]
    settings = {'format': LOG_FORMAT, 'target': [float(v) for v in target_xyz],
                'backend': backend, 'control_period': float(control_period),
                'max_evaluations': int(budget), 'optimiser': OPTIMISER_NAMES[optimiser],
                'nlopt': f'{nlopt.version_major()}.{nlopt.version_minor()}.'
                         f'{nlopt.version_bugfix()}',
                'mujoco': mujoco.__version__, 'model_sha256': model}
    if optimiser == 'cma-es':
        import cma
        settings['cma'] = cma.__version__.split()[0]
    if seed is not None:
        settings['seed'] = int(seed)
    if primitive != 'single':
        settings['primitive'] = primitive
    return settings


class LogError(ValueError):
    """A log that cannot be read or resumed, with the reason."""


def read_log(path):
    """(settings or None, evaluation records) of a log; LogError for a damaged one.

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
        l_star = record.get('l_star')
        if l_star is not None and not math.isfinite(l_star):
            record = {**record, 'l_star': None,
                      'l_star_reason': f'not finite ({l_star}): no finite distance was seen'}
        self._file.write(json.dumps(record, allow_nan=False) + '\n')
        self._file.flush()

    def close(self) -> None:
        """Close the file."""
        self._file.close()
