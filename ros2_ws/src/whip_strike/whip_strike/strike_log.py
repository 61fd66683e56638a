"""
A strike's log and its result: what the strike writes, and what is read back from it.

One JSON-lines log: the settings first, then every episode in order (`evaluation`), each
with its `kind`:
- `simulated`: the planner's, on its model (`model`, `whip`, `purpose`, `params`, `l_star`,
  `hit`, `distance`);
- `throw`: on the plant (`throw`, `params`, `l_star`, `hit`, `closest_node`,
  `closest_time`, `end_time`, `wall_s`, `planned_on`, `planning_s`, `frames` or
  `frames_sha256`, `provenance`; `fit_rms_m` after an identification; on the wall clock
  `deadline_misses`, `longest_miss_run` and `guard_tripped`);
- `out_of_reach`: the strike's last record when the whip cannot strike the target at all
  (`margin_m`, `why`).
The settings hold the target, atlas, backend, control period, duration, throws and the
planner's settings; `sensing` "mocap" with the motion capture's settings (`mocap`), and
`clock` "wall", where they are not the default whip_state and lockstep.
"""
from dataclasses import dataclass, field
import math

from whip_mocap.capture import MarkerFrames
from whip_search.evaluation_log import EvaluationLog, log_exists, LogError, read_log

from .simulator import Frames

STRIKE_FORMAT = 1
MODEL = {'node_mass': 1.0, 'link_length': 1.0, 'stiffness': 1.0, 'damping': 1.0}
DEADLINE_KEYS = ('deadline_misses', 'longest_miss_run', 'guard_tripped')


@dataclass
class StrikeResult:
    """What a strike found: the best throw, throws and simulated episodes, times."""

    target: list
    hit: bool
    throws: int
    l_star: float
    params: list
    simulated_episodes: int
    planning_s: float
    wall_s: float
    log: str
    whip: dict                   # the whip the last throw was planned on (factors)
    stopped: bool = False
    replayed: int = 0            # throws taken from a resumed log
    sensing: str = 'whip_state'  # or 'mocap'
    clock: str = 'lockstep'      # or 'wall'
    out_of_reach: bool = False
    reach_margin_m: float = None  # the whip's full stretch less the target's distance (m)
    deadlines: list = field(default_factory=list)    # per throw on the wall clock
    reach_why: str = ''          # what bounds the reach, in one line

    def as_dict(self) -> dict:
        """Return `whip strike --json`'s object."""
        found = {'target': self.target, 'hit': self.hit, 'throws': self.throws,
                 'l_star': self.l_star, 'params': self.params,
                 'simulated_episodes': self.simulated_episodes,
                 'planning_s': self.planning_s, 'wall_s': self.wall_s, 'log': self.log,
                 'sensing': self.sensing, 'clock': self.clock,
                 'out_of_reach': self.out_of_reach, 'reach_margin_m': self.reach_margin_m}
        if self.clock == 'wall':
            found['deadlines'] = self.deadlines
        if self.out_of_reach:
            found['reach_why'] = self.reach_why
        return found


def strike_settings(xyz, plant, atlas, max_throws: int, planner: dict) -> dict:
    """Return a strike log's settings line (its sensing and clock where not the default)."""
    settings = {'strike': STRIKE_FORMAT, 'target': xyz, 'atlas': atlas.sha256,
                'backend': plant.backend, 'control_period': float(plant.control_period),
                'duration': float(plant.duration), 'max_throws': max_throws,
                'planner': planner}
    if plant.sensing == 'mocap':
        settings.update(sensing='mocap', mocap=plant.mocap.as_dict())
    if plant.clock == 'wall':
        settings['clock'] = 'wall'
    return settings


def frames_of(record: dict):
    """Return a logged throw's frames: a motion capture's markers, or whip_state."""
    data = record['frames']
    return MarkerFrames.from_dict(data) if 'marker_nodes' in data else Frames.from_dict(data)


class StrikeLog:
    """The strike's log: episodes written in order, or replayed from a resumed log."""

    def __init__(self, path, settings: dict, resume: bool):
        """Open `path` (refused if it exists, unless resumed with the same settings)."""
        self.path, self.logged, self.count = path, [], 0
        if path.is_dir():
            raise ValueError(f'{path} is a directory, not a log file')
        if resume:
            if not log_exists(path):
                raise LogError(f'{path}: no such log to resume')
            logged, self.logged = read_log(path)
            if logged != settings:
                changed = sorted(k for k in set(settings) | set(logged or {})
                                 if (logged or {}).get(k) != settings.get(k))
                raise LogError(f'{path} was made with other settings ({", ".join(changed)} '
                               'differ): resume it with the settings it records')
        path.parent.mkdir(parents=True, exist_ok=True)
        self._log = EvaluationLog(path, settings, append=resume)

    def next_logged(self, kind: str, params):
        """Return the logged record of the next episode, or None past the log's end."""
        if self.count >= len(self.logged):
            return None
        record = self.logged[self.count]
        if record.get('kind') != kind or record['params'] != list(params):
            raise LogError(f'{self.path}: evaluation {self.count + 1} differs from what the '
                           'strike asks now; the log is not of this strike')
        return record

    def write(self, record: dict) -> None:
        """Count an episode; log it unless it was replayed."""
        self.count += 1
        if self.count > len(self.logged):
            self._log.write({'evaluation': self.count, **record})

    def close(self) -> None:
        """Close the file."""
        self._log.close()


def read_strike(log_path, replayed: int = 0) -> StrikeResult:
    """Return a strike's result from its log (LogError if it is not a strike's)."""
    settings, records = read_log(log_path)
    if not settings or 'strike' not in settings:
        raise LogError(f'{log_path} is not a strike log')
    throws = [r for r in records if r.get('kind') == 'throw']
    reach = next((r for r in records if r.get('kind') == 'out_of_reach'), None)
    simulated = sum(r.get('kind') == 'simulated' for r in records)
    planning_s = planning_total(throws)
    wall_s = planning_s + sum(r['wall_s'] for r in throws)
    found = {'sensing': settings.get('sensing', 'whip_state'),
             'clock': settings.get('clock', 'lockstep'), 'out_of_reach': reach is not None,
             'reach_margin_m': reach['margin_m'] if reach else None,
             'reach_why': reach['why'] if reach else '',
             'deadlines': [deadlines_of(r) for r in throws]
             if settings.get('clock') == 'wall' else []}
    if not throws:
        return StrikeResult(settings['target'], False, 0, math.inf, [], simulated, planning_s,
                            wall_s, str(log_path), dict(MODEL), replayed=replayed, **found)
    best = min(throws, key=lambda r: r['l_star'])
    return StrikeResult(settings['target'], bool(best['hit']), len(throws),
                        float(best['l_star']), list(best['params']), simulated, planning_s,
                        wall_s, str(log_path), throws[-1]['planned_on'], replayed=replayed,
                        **found)


def planning_total(throws) -> float:
    """
    Return a strike's planning time from its throws' running totals (`planning_s`).

    A strike resumed before its replayed throws restored their totals counted again from
    0 after the stop: a total smaller than the one before starts a new count.
    """
    total = last = 0.0
    for record in throws:
        total += record['planning_s'] - (last if record['planning_s'] >= last else 0.0)
        last = record['planning_s']
    return total


def deadlines_of(record: dict) -> dict:
    """Return a wall-clock throw's deadline figures, as the JSON gives them."""
    return {'throw': record['throw'], **{key: record[key] for key in DEADLINE_KEYS}}
