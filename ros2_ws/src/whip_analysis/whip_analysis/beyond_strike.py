"""
`whip beyond`'s strike study: the judged cases of docs/beyond/strike-protocol.md, and tuning.

Every case is a strike into its own log (logs/strike/ for the judged set,
logs/strike-tuning/RUN/ for a tuning run), run as a Ray task; a finished log is read, not
run again, and an interrupted one is resumed. The report is computed from the logs.
"""
from dataclasses import asdict
import json
import math
from pathlib import Path
import statistics

from whip_search.evaluation_log import compress_logs, log_exists, logs_in
from whip_strike.planner import PlannerSettings

from . import strike_cases
from .beyond import full_reach, HIT_DISTANCE

STRIKE_DIR = 'strike'
TUNING_DIR = 'strike-tuning'
REFERENCE_FILE = 'reference.json'
MODEL = 'model'
WITHIN = (1, 3, 5, 10)

_atlases = {}


def strike_job(job) -> dict:
    """Task: one strike case into its log (resumed); the result's JSON object."""
    from whip_strike.atlas import Atlas
    from whip_strike.simulator import SimulatedPlant, whip_of
    from whip_strike.strike import Strike
    xyz, factors, atlas_path, log_path, settings, max_throws = job
    if atlas_path not in _atlases:
        _atlases[atlas_path] = Atlas.read(atlas_path)
    plant = SimulatedPlant(whip_of(factors) if factors else None)
    log_path = Path(log_path)
    strike = Strike(target=xyz, plant=plant, atlas=_atlases[atlas_path],
                    max_throws=max_throws, log_path=log_path,
                    resume=log_exists(log_path), planner=PlannerSettings(**settings))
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


def run_cases(directory: Path, case_list, atlas_path, settings: PlannerSettings,
              map_jobs, report_only: bool = False) -> list:
    """
    Run (or read) every case's strike; [(target, whip label, result)] in order.

    With `report_only` nothing runs: a case whose log is not finished has result None.
    """
    directory.mkdir(parents=True, exist_ok=True)
    jobs = [(list(t.xyz), factors, str(atlas_path), str(directory / f'{label}-{t.name}.jsonl'),
             asdict(settings), strike_cases.MAX_THROWS) for t, label, factors in case_list]
    if report_only:
        results = [finished_result(Path(job[3]), strike_cases.MAX_THROWS) for job in jobs]
    else:
        results = map_jobs(strike_job, jobs)
    return [(t, label, r) for (t, label, _), r in zip(case_list, results)]


def finished_result(log_path: Path, max_throws: int):
    """Return the result (JSON object) of a finished strike's log, else None."""
    from whip_strike.strike import read_strike
    if not log_exists(log_path):
        return None
    result = read_strike(log_path)
    return result.as_dict() if result.hit or result.throws >= max_throws else None


def tune(log_dir: Path, name: str, atlas_path, settings: PlannerSettings, map_jobs,
         note: str = '', report=print) -> dict:
    """
    Run the tuning set with `settings` into strike-tuning/NAME; return its summary.

    `note` says what else differs from the run before (a change of method, not a setting).
    """
    cells = reference(log_dir, map_jobs)
    case_list = cases(strike_cases.tuning_targets(cells), strike_cases.tuning_whips(), cells)
    directory = log_dir / TUNING_DIR / name
    directory.mkdir(parents=True, exist_ok=True)
    (directory / 'settings.json').write_text(json.dumps({**asdict(settings),
                                                        'note': note}) + '\n')
    results = run_cases(directory, case_list, atlas_path, settings, map_jobs)
    compress_logs(directory)
    summary = summarise(results)
    report(json.dumps({'run': name, 'settings': asdict(settings), **summary}))
    return summary


def summarise(results) -> dict:
    """Return the study's measures of [(target, whip label, result)] (see the protocol)."""
    model = [r for _, label, r in results if label == MODEL]
    whips = [r for _, label, r in results if label != MODEL]
    limit = strike_cases.MAX_THROWS

    def throws(r):
        return r['throws'] if r['hit'] else limit + 1
    return {
        'model_cases': len(model), 'model_hits': sum(r['hit'] for r in model),
        'model_one_throw': sum(r['hit'] and r['throws'] == 1 for r in model),
        'model_median_episodes': _median([_episodes_to_hit(r) for r in model]),
        'whip_cases': len(whips), 'whip_hits': sum(r['hit'] for r in whips),
        'whip_median_throws': _median([throws(r) for r in whips]),
        'whip_within': {n: sum(throws(r) <= n for r in whips) for n in WITHIN},
        'whip_median_episodes': _median([_episodes_to_hit(r) for r in whips]),
        'whip_median_planning_s': _median([r['planning_s'] for r in whips]),
        'largest_planning_s': max([r['planning_s'] for r in model + whips], default=0.0),
    }


def _episodes_to_hit(result) -> float:
    """Return a case's simulated episodes to its hit; a miss counts as more than any."""
    return result['simulated_episodes'] if result['hit'] else math.inf


def _median(values):
    return statistics.median(values) if values else None


def judged(log_dir: Path, atlas_path, map_jobs, report_only: bool = False) -> tuple:
    """Run (or read) the judged cases; (results, cells, targets, whips)."""
    cells = reference(log_dir, map_jobs)
    targets = strike_cases.judged_targets(cells)
    whips = strike_cases.judged_whips()
    results = run_cases(log_dir / STRIKE_DIR, cases(targets, whips, cells), atlas_path,
                        PlannerSettings(), map_jobs, report_only)
    return results, cells, targets, whips


def tuning_runs(log_dir: Path) -> list:
    """Return [(run name, settings, summary)] of every logged tuning run, by name."""
    from whip_strike.strike import read_strike
    runs = []
    for directory in sorted((log_dir / TUNING_DIR).glob('*/')):
        settings = json.loads((directory / 'settings.json').read_text())
        settings.setdefault('note', '')
        results = []
        for path in logs_in(directory):
            label = path.stem.split('-')[0]
            results.append((None, label, read_strike(path).as_dict()))
        runs.append((directory.name, settings, summarise(results)))
    return runs


def strike_section(log_dir: Path, atlas_path, map_jobs, report_only: bool = False) -> list:
    """Return the report's section on `whip strike` (see the protocol)."""
    results, cells, targets, whips = judged(log_dir, atlas_path, map_jobs, report_only)
    pending = [(t, label) for t, label, r in results if r is None]
    results = [(t, label, r) for t, label, r in results if r is not None]
    summary = summarise(results)
    study = [(t, label, r) for t, label, r in results if t.kind == 'study']
    lines = ['## Strike any point (`whip strike`)', '',
             'Judged as [strike-protocol.md](strike-protocol.md) says, written before any '
             f'setting was tuned: {len(targets)} targets (the six study targets, '
             f'{strike_cases.JUDGED_INSIDE} inside the workspace, {strike_cases.JUDGED_EDGE} '
             f'at its edge), {len(whips)} whips with each field within '
             f"{strike_cases.WHIP_SPREAD:.0%} of the model's, at most "
             f'{strike_cases.MAX_THROWS} throws; the workspace has {len(cells)} of its '
             f'{_sector_cells()} direction cells. Logs: logs/strike/.', '']
    if pending:
        lines += [f'**The study is not finished**: {len(results)} of '
                  f'{len(results) + len(pending)} cases are, and the figures below are '
                  f'theirs alone ({sum(label == MODEL for _, label in pending)} cases on the '
                  f'model and {sum(label != MODEL for _, label in pending)} on whips not the '
                  'model to come; `whip beyond` resumes it).', '']
    margins = [_margin(t, dict(whips).get(label)) for t, label, _ in results]
    lines += _summary_lines(summary, study)
    lines += _margin_lines(results, margins)
    lines += _planning_lines(results)
    lines += _case_table(results, margins)
    lines += _tuning_lines(log_dir)
    return lines


def _sector_cells() -> int:
    width = strike_cases.SECTOR_CELL_DEG
    return round((strike_cases.SECTOR_AZIMUTH[1] - strike_cases.SECTOR_AZIMUTH[0]) / width) * \
        round((strike_cases.SECTOR_ELEVATION[1] - strike_cases.SECTOR_ELEVATION[0]) / width)


def _summary_lines(summary, study) -> list:
    limit = strike_cases.MAX_THROWS
    model_study = [r for _, label, r in study if label == MODEL]
    within = summary['whip_within']
    cases_n = summary['whip_cases']
    return [
        '| | cases | hit | median | within 1 / 3 / 5 / 10 throws | simulated episodes '
        '(median) | planning (median, s) |', '|---|---|---|---|---|---|---|',
        f'| on the model | {summary["model_cases"]} | {summary["model_hits"]} | '
        f'{summary["model_one_throw"]} in one throw | | '
        f'{_fmt(summary["model_median_episodes"])} | |',
        f'| on whips not the model | {cases_n} | {summary["whip_hits"]} | '
        f'{_throws(summary["whip_median_throws"], limit)} throws | '
        + ' / '.join(f'{within[n]} ({100 * within[n] / max(cases_n, 1):.0f}%)'
                     for n in WITHIN) +
        f' | {_fmt(summary["whip_median_episodes"])} | '
        f'{_fmt(summary["whip_median_planning_s"])} |', '',
        _study_targets_line(model_study) +
        f' Longest planning of a case: {summary["largest_planning_s"]:.0f} s (a case resumed '
        'after a stop counts in its planning the episodes it simulated again to resume).', '']


def _study_targets_line(model_study) -> str:
    """Return what the study targets on the model took: episodes in all, first-throw hits."""
    done = len(model_study)
    which = 'The six study targets on the model' if done == 6 else \
        f'The {done} of the six study targets finished on the model'
    return (f'{which}: {sum(r["simulated_episodes"] for r in model_study)} simulated episodes '
            f'in all, {sum(r["hit"] and r["throws"] == 1 for r in model_study)} of {done} '
            'hit at the first throw.')


def _margin(target, factors) -> float:
    """Return how far inside its whip's full reach a target lies (m; < 0 beyond it)."""
    return full_reach(factors) - math.dist((0, 0, 0), target.xyz)


def _margin_lines(results, margins) -> list:
    """Return the whip cases' hits split by the target's margin inside the full reach."""
    near = HIT_DISTANCE
    bins = {'beyond': [0, 0], 'near': [0, 0], 'inside': [0, 0]}       # [cases, hits]
    for (_, label, r), margin in zip(results, margins):
        if label != MODEL:
            kind = 'beyond' if margin < 0 else 'near' if margin < near else 'inside'
            bins[kind][0] += 1
            bins[kind][1] += bool(r['hit'])
    return [f'The reach the protocol admits is a necessary condition: a target up to a hit '
            f"distance ({near:.2f} m) beyond the whip's full reach (arm and whip stretched in "
            'a line) counts as reachable. On whips not the model, by the margin of the target '
            "inside its whip's full reach (each case's is in the table): beyond it, "
            f'{bins["beyond"][1]} of {bins["beyond"][0]} cases hit; less than {near:.2f} m '
            f'inside, {bins["near"][1]} of {bins["near"][0]}; {near:.2f} m or more inside, '
            f'{bins["inside"][1]} of {bins["inside"][0]}.', '']


def _planning_lines(results) -> list:
    """Return the spread of planning time per simulated episode (what contention adds)."""
    per_episode = sorted(r['planning_s'] / r['simulated_episodes'] for _, _, r in results
                         if r['simulated_episodes'])
    if not per_episode:
        return []
    quartile = per_episode[min(len(per_episode) - 1, math.ceil(0.75 * len(per_episode)) - 1)]
    return [f'Planning time per simulated episode over the cases: median '
            f'{statistics.median(per_episode):.1f} s, 75th percentile {quartile:.1f} s, largest '
            f'{per_episode[-1]:.1f} s. The study plans on one core at the lowest priority, on a '
            "machine it shares with other work: a case's planning time counts the time it "
            'waited for that core.', '']


def _case_table(results, margins) -> list:
    lines = ['| target | kind | whip | margin to full reach (m) | hit | throws | simulated '
             'episodes | planning (s) |', '|---|---|---|---|---|---|---|---|']
    for (target, label, r), margin in zip(results, margins):
        lines.append(f'| {target.name} | {target.kind} | {label} | {margin:.3f} | '
                     f'{"yes" if r["hit"] else "no"} | {r["throws"]} | '
                     f'{r["simulated_episodes"]} | {r["planning_s"]:.0f} |')
    return lines + ['']


def _tuning_lines(log_dir: Path) -> list:
    runs = tuning_runs(log_dir)
    adopted = asdict(PlannerSettings())
    lines = ['### How the settings were chosen', '',
             'On the tuning set only (strike-protocol.md): every run below is logged in '
             'logs/strike-tuning/RUN/.', '',
             '| run | settings (those not adopted) | what else changed | model: planned hits, '
             'median episodes | whips: cases hit, median throws, median episodes |',
             '|---|---|---|---|---|']
    for name, settings, summary in runs:
        note = settings.pop('note')
        changed = {k: v for k, v in settings.items() if adopted.get(k) != v}
        lines.append(f'| {name} | {json.dumps(changed) if changed else "the adopted"} | '
                     f'{note} | {summary["model_hits"]}/{summary["model_cases"]}, '
                     f'{_fmt(summary["model_median_episodes"])} | '
                     f'{summary["whip_hits"]}/{summary["whip_cases"]}, '
                     f'{_fmt(summary["whip_median_throws"])}, '
                     f'{_fmt(summary["whip_median_episodes"])} |')
    return lines + ['']


def _throws(median, limit: int) -> str:
    """Return a median of throws, misses counted as more than `limit`."""
    if median is None:
        return '-'
    return f'> {limit}' if median > limit else f'{median:g}'


def _fmt(value) -> str:
    if value is None:
        return '-'
    return 'a miss' if math.isinf(value) else f'{round(value, 1):g}'
