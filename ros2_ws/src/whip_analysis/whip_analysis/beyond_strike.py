"""
`whip beyond`'s strike studies: their cases run (or read) into logs, and tuning runs.

Every case is a strike into its own log; a finished log is read, not run again, and an
interrupted one is resumed. The first study (docs/beyond/strike-protocol.md, logs/strike/)
is finished and read as it stands. The second (strike-protocol-2.md) has three columns:
ideal sensing and the motion capture in lockstep, run here in-process (logs/strike2/,
logs/strike2-mocap/), one case after another with planning on two processes; and the
motion capture on the wall clock over the nodes, run by `whip beyond --wall-clock`
(whip_tools) into logs/strike2-wall/ and read here. Tuning runs go to
logs/strike-tuning/RUN/ (and RUN-mocap/). The report (beyond_strike_report.py) is computed
from the logs.
"""
from dataclasses import asdict
import json
from pathlib import Path

from whip_search.evaluation_log import compress_logs, log_exists, logs_in
from whip_strike.planner import PlannerSettings

from . import strike_cases

STRIKE_DIR = 'strike'
STUDY2_DIRS = {'whip_state': 'strike2', 'mocap': 'strike2-mocap', 'wall': 'strike2-wall'}
TUNING_DIR = 'strike-tuning'
REFERENCE_FILE = 'reference.json'
MODEL = 'model'
PLANNING_WORKERS = 2           # the second study plans on both cores, one case at a time

_atlases = {}


def strike_job(job: dict) -> dict:
    """Task: one strike case into its log (resumed); the result's JSON object."""
    from whip_mocap.capture import CaptureSettings
    from whip_strike.atlas import Atlas
    from whip_strike.simulator import SimulatedPlant, whip_of
    from whip_strike.strike import Strike
    if job['atlas'] not in _atlases:
        _atlases[job['atlas']] = Atlas.read(job['atlas'])
    plant = SimulatedPlant(whip_of(job['factors']) if job['factors'] else None,
                           job.get('period'), mocap=CaptureSettings() if job.get('mocap')
                           else None)
    log_path = Path(job['log'])
    strike = Strike(target=job['xyz'], plant=plant, atlas=_atlases[job['atlas']],
                    max_throws=job['max_throws'], log_path=log_path,
                    resume=log_exists(log_path), planner=PlannerSettings(**job['planner']),
                    workers=job.get('workers', 1))
    return strike.run().as_dict()


def reference(log_dir: Path, map_jobs) -> set:
    """Return the workspace cells: from the reference log, or simulated and logged."""
    path = log_dir / STRIKE_DIR / REFERENCE_FILE
    if path.exists():
        return {tuple(c) for c in json.loads(path.read_text())['cells']}
    crossed = map_jobs(strike_cases.reference_sweep, strike_cases.reference_sample())
    cells = sorted({tuple(c) for movement in crossed for c in movement})
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({'seed': strike_cases.REFERENCE_SEED,
                                'movements': strike_cases.REFERENCE_MOVEMENTS,
                                'radius': strike_cases.REFERENCE_RADIUS,
                                'cells': [list(c) for c in cells]}) + '\n')
    return set(cells)


def cases(targets, whips, cells) -> list:
    """[(target, whip label, factors)]: each target on the model, then on each reaching whip."""
    found = [(t, MODEL, None) for t in targets]
    found += [(t, label, factors) for t in targets for label, factors in whips
              if strike_cases.reachable(t, factors, cells)]
    return found


def unreachable(targets, whips, cells) -> list:
    """[(target, whip label)]: the pairs the whip cannot reach, listed and not run."""
    return [(t, label) for t in targets for label, factors in whips
            if not strike_cases.reachable(t, factors, cells)]


def case_log(directory: Path, target, label: str) -> Path:
    """Return the log of one case."""
    return directory / f'{label}-{target.name}.jsonl'


def run_cases(directory: Path, case_list, atlas_path, settings: PlannerSettings,
              map_jobs, report_only: bool = False, **options) -> list:
    """
    Run (or read) every case's strike; [(target, whip label, result)] in order.

    `options` go into each job (`period`, `mocap`, `workers`). With `report_only` nothing
    runs: a case whose log is not finished has result None.
    """
    directory.mkdir(parents=True, exist_ok=True)
    jobs = [{'xyz': list(t.xyz), 'factors': factors, 'atlas': str(atlas_path),
             'log': str(case_log(directory, t, label)), 'planner': asdict(settings),
             'max_throws': strike_cases.MAX_THROWS, **options}
            for t, label, factors in case_list]
    if report_only:
        results = [finished_result(Path(job['log']), strike_cases.MAX_THROWS) for job in jobs]
    else:
        results = map_jobs(strike_job, jobs)
    return [(t, label, r) for (t, label, _), r in zip(case_list, results)]


def read_cases(directory: Path, case_list) -> list:
    """[(target, whip label, result or None)] of cases run elsewhere (or not yet)."""
    return [(t, label, finished_result(case_log(directory, t, label), strike_cases.MAX_THROWS))
            for t, label, _ in case_list]


def finished_result(log_path: Path, max_throws: int):
    """Return the result (JSON object) of a finished strike's log, else None."""
    from whip_strike.strike_log import read_strike
    if not log_exists(log_path):
        return None
    result = read_strike(log_path)
    finished = result.hit or result.throws >= max_throws or result.out_of_reach
    return result.as_dict() if finished else None


def first_study(log_dir: Path, map_jobs) -> tuple:
    """Read the first judged study as it stands; (results, cells, targets, whips)."""
    cells = reference(log_dir, map_jobs)
    targets = strike_cases.judged_targets(cells)
    whips = strike_cases.judged_whips()
    return read_cases(log_dir / STRIKE_DIR, cases(targets, whips, cells)), cells, targets, whips


def study2_cases(cells) -> tuple:
    """Return the second study's (targets, whips, cases), or None before its draw."""
    if strike_cases.STUDY2_TARGET_SEED is None:
        return None
    targets, whips = strike_cases.study2_targets(cells), strike_cases.study2_whips()
    return targets, whips, cases(targets, whips, cells)


def wall_cases(case_list) -> list:
    """Return the cases of the wall-clock column: the first STUDY2_WALL_CASES on whips."""
    return [c for c in case_list if c[1] != MODEL][:strike_cases.STUDY2_WALL_CASES]


def study2(log_dir: Path, atlas_path, map_jobs, report_only: bool = False):
    """Run (or read) the second study's lockstep columns, read its wall-clock one; or None."""
    cells = reference(log_dir, map_jobs)
    drawn = study2_cases(cells)
    if drawn is None:
        return None
    targets, whips, case_list = drawn
    options = {'period': strike_cases.STUDY2_PERIOD, 'workers': PLANNING_WORKERS}
    columns = {sensing: run_cases(log_dir / STUDY2_DIRS[sensing], case_list, atlas_path,
                                  PlannerSettings(), _one_by_one, report_only,
                                  mocap=sensing == 'mocap', **options)
               for sensing in ('whip_state', 'mocap')}
    columns['wall'] = read_cases(log_dir / STUDY2_DIRS['wall'], wall_cases(case_list))
    return columns, cells, targets, whips


def _one_by_one(function, jobs) -> list:
    """Run jobs in this process in turn (each plans on its own pool of processes)."""
    return [function(job) for job in jobs]


def tune(log_dir: Path, name: str, atlas_path, settings: PlannerSettings, map_jobs,
         note: str = '', report=print) -> dict:
    """
    Run the tuning set with `settings` into strike-tuning/NAME and NAME-mocap; summaries.

    The second study's two lockstep columns, at its control period. `note` says what else
    differs from the run before (a change of method, not a setting).
    """
    from .beyond_strike_report import summarise
    cells = reference(log_dir, map_jobs)
    case_list = cases(strike_cases.tuning_targets(cells), strike_cases.tuning_whips(), cells)
    summaries = {}
    for run, mocap in ((name, False), (f'{name}-mocap', True)):
        directory = log_dir / TUNING_DIR / run
        directory.mkdir(parents=True, exist_ok=True)
        (directory / 'settings.json').write_text(json.dumps(
            {**asdict(settings), 'note': note, 'sensing': 'mocap' if mocap else 'whip_state',
             'control_period': strike_cases.STUDY2_PERIOD}) + '\n')
        results = run_cases(directory, case_list, atlas_path, settings, _one_by_one,
                            period=strike_cases.STUDY2_PERIOD, mocap=mocap,
                            workers=PLANNING_WORKERS)
        compress_logs(directory)
        summaries[run] = summarise(results)
        report(json.dumps({'run': run, 'settings': asdict(settings), **summaries[run]}))
    return summaries


def tuning_runs(log_dir: Path) -> list:
    """Return [(run name, settings, summary)] of every logged tuning run, by name."""
    from whip_strike.strike_log import read_strike

    from .beyond_strike_report import summarise
    runs = []
    for directory in sorted((log_dir / TUNING_DIR).glob('*/')):
        settings = json.loads((directory / 'settings.json').read_text())
        settings.setdefault('note', '')
        results = [(None, path.stem.split('-')[0], read_strike(path).as_dict())
                   for path in logs_in(directory)]
        runs.append((directory.name, settings, summarise(results)))
    return runs
