"""
The report's section on `whip strike`: both judged studies, tuning, and what it all cost.

Every figure is computed from the logs (beyond_strike.py reads or runs them): the second
study's three columns side by side on the same cases, the first study as it stands, the
tuning runs, and a cost table of everything simulated for the strike.
"""
import json
import math
from pathlib import Path
import statistics

from whip_common.study import EPISODE_DURATION
from whip_search.evaluation_log import logs_in, read_log

from . import strike_cases
from .beyond import full_reach
from .beyond_strike import (
    first_study,
    MODEL,
    STRIKE_DIR,
    study2,
    STUDY2_DIRS,
    TUNING_DIR,
    tuning_runs,
    unreachable,
)

WITHIN = (1, 3, 5, 10)
COLUMN_NAMES = {'whip_state': 'ideal sensing, lockstep', 'mocap': 'motion capture, lockstep',
                'wall': 'motion capture, wall clock'}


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
        'model_median_planning_s': _median([r['planning_s'] for r in model]),
        'whip_cases': len(whips), 'whip_hits': sum(r['hit'] for r in whips),
        'whip_median_throws': _median([throws(r) for r in whips]),
        'whip_within': {n: sum(throws(r) <= n for r in whips) for n in WITHIN},
        'whip_median_episodes': _median([_episodes_to_hit(r) for r in whips]),
        'whip_median_planning_s': _median([r['planning_s'] for r in whips]),
        'largest_planning_s': max([r['planning_s'] for r in model + whips], default=0.0),
    }


def strike_section(log_dir: Path, atlas_path, map_jobs, report_only: bool = False) -> list:
    """Return the report's section on `whip strike` (the protocols' measures)."""
    lines = ['## Strike any point (`whip strike`)', '']
    second = study2(log_dir, atlas_path, map_jobs, report_only)
    lines += study2_lines(second) if second else [
        'The second judged study ([strike-protocol-2.md](strike-protocol-2.md)) has not been '
        'drawn yet: its seeds are read off the commit that freezes its method.', '']
    lines += first_study_lines(*first_study(log_dir, map_jobs))
    lines += _tuning_lines(log_dir) + cost_lines(log_dir, atlas_path)
    return lines


def study2_lines(second) -> list:
    """Return the second study's lines: its columns side by side, then its cases."""
    columns, cells, targets, whips = second
    done = {c: [(t, label, r) for t, label, r in rows if r is not None]
            for c, rows in columns.items()}
    lines = ['### The second study: as a robot would throw and see', '',
             'Judged as [strike-protocol-2.md](strike-protocol-2.md) says, written before its '
             f'tuning run and its draw: {len(targets)} targets (the six study targets, '
             f'{strike_cases.STUDY2_INSIDE} inside, {strike_cases.STUDY2_EDGE} at the edge; '
             f'seed {strike_cases.STUDY2_TARGET_SEED}), {len(whips)} whips (seed '
             f'{strike_cases.STUDY2_WHIP_SEED}), at most {strike_cases.MAX_THROWS} throws at '
             f'{strike_cases.STUDY2_PERIOD * 1e3:g} ms, planning on 2 processes. Logs: '
             + ', '.join(f'logs/{STUDY2_DIRS[c]}/' for c in columns) + '.', '']
    pending = {c: sum(r is None for _, _, r in rows) for c, rows in columns.items()}
    if any(pending.values()):
        lines += ['**The study is not finished**: cases still to come, '
                  + ', '.join(f'{COLUMN_NAMES[c]} {n}' for c, n in pending.items() if n)
                  + '; the figures below are those of the cases finished.', '']
    lines += _columns_table({c: summarise(rows) for c, rows in done.items()})
    lines += _study_target_lines(done) + _wall_lines(done.get('wall', []))
    lines += _whip_factor_lines(whips) + _unreachable_lines(unreachable(targets, whips, cells))
    lines += _case_table2(columns, dict(whips))
    return lines


def _columns_table(summaries: dict) -> list:
    limit = strike_cases.MAX_THROWS
    lines = ['| column | model: cases, hit, median episodes, median planning (s) | whips: '
             'cases, hit | median throws | within 1 / 3 / 5 / 10 | median episodes | '
             'planning median / largest (s) |', '|---|---|---|---|---|---|---|']
    for column, s in summaries.items():
        lines.append(
            f'| {COLUMN_NAMES[column]} | {s["model_cases"]}, {s["model_hits"]}, '
            f'{_fmt(s["model_median_episodes"])}, {_fmt(s["model_median_planning_s"])} | '
            f'{s["whip_cases"]}, {s["whip_hits"]} | {_throws(s["whip_median_throws"], limit)} '
            f'| {" / ".join(str(s["whip_within"][n]) for n in WITHIN)} | '
            f'{_fmt(s["whip_median_episodes"])} | {_fmt(s["whip_median_planning_s"])} / '
            f'{s["largest_planning_s"]:.0f} |')
    return lines + ['', 'A miss counts as more than the most throws in a median of throws, '
                    'and as more than any count in a median of episodes.', '']


def _study_target_lines(done: dict) -> list:
    lines = []
    for column, rows in done.items():
        study = [(t, label, r) for t, label, r in rows if t.kind == 'study']
        model = [r for _, label, r in study if label == MODEL]
        whip = [r for _, label, r in study if label != MODEL]
        missed = [t.name for t, label, r in study if label == MODEL and not r['hit']]
        if not study:
            continue
        on_model = (f'the study targets on the model {sum(r["hit"] for r in model)} of '
                    f'{len(model)} hit ({sum(r["hit"] and r["throws"] == 1 for r in model)} at '
                    f'the first throw{"; never hit: " + ", ".join(missed) if missed else ""}), '
                    f'{sum(r["simulated_episodes"] for r in model)} simulated episodes in all; '
                    if model else 'the study targets: ')
        lines.append(f'- {COLUMN_NAMES[column]}: {on_model}on the whips '
                     f'{sum(r["hit"] for r in whip)} of {len(whip)} hit.')
    return lines + [''] if lines else []


def _wall_lines(rows) -> list:
    deadlines = [d for _, _, r in rows for d in r.get('deadlines', [])]
    if not deadlines:
        return []
    missed = [d for d in deadlines if d['deadline_misses']]
    misses = sum(d['deadline_misses'] for d in deadlines)
    tripped = sum(d['guard_tripped'] for d in deadlines)
    # A throw not stopped by the guard runs the whole episode: one deadline per tick.
    ticks = round(EPISODE_DURATION / strike_cases.STUDY2_PERIOD) + 1
    rate = '' if tripped else f' ({misses / (ticks * len(deadlines)):.2%} of {ticks:,} a throw)'
    return [f'On the wall clock: {len(deadlines)} throws, {len(missed)} with a missed deadline, '
            f'{misses} missed deadlines in all{rate}, the longest run '
            f'{max(d["longest_miss_run"] for d in deadlines)}, {tripped} stopped by the guard.',
            '']


def _whip_factor_lines(whips) -> list:
    fields = ('node_mass', 'link_length', 'stiffness', 'damping')
    lines = ['| whip | ' + ' | '.join(fields) + ' | full reach (m) |',
             '|---|' + '---|' * (len(fields) + 1)]
    for label, factors in whips:
        lines.append(f'| {label} | ' + ' | '.join(f'{factors[f]:.3f}' for f in fields)
                     + f' | {full_reach(factors):.3f} |')
    return ["The whips, as factors of the model's fields:", ''] + lines + ['']


def _unreachable_lines(pairs) -> list:
    named = ', '.join(f'{t.name} on {label}' for t, label in pairs) or 'none'
    return [f'Pairs a whip cannot reach (not run): {len(pairs)}: {named}.', '']


def _case_table2(columns: dict, whips: dict) -> list:
    results = {c: {(t.name, label): r for t, label, r in rows} for c, rows in columns.items()}
    lines = ['| target | kind | whip | margin to full reach (m) | '
             + ' | '.join(f'{COLUMN_NAMES[c]}: hit, throws, episodes, planning (s)'
                          for c in columns) + ' |',
             '|---|---|---|---|' + '---|' * len(columns)]
    for target, label, _ in columns['whip_state']:
        cells = []
        for column in columns:
            r = results[column].get((target.name, label))
            cells.append('' if r is None else f'{"hit" if r["hit"] else "miss"}, '
                         f'{r["throws"]}, {r["simulated_episodes"]}, {r["planning_s"]:.0f}')
        lines.append(f'| {target.name} | {target.kind} | {label} | '
                     f'{_margin(target, whips.get(label)):.3f} | ' + ' | '.join(cells) + ' |')
    return lines + ['']


def first_study_lines(results, cells, targets, whips) -> list:
    """Return the first study's summary, as it stands (its logs are not run again)."""
    done = [(t, label, r) for t, label, r in results if r is not None]
    summary = summarise(done)
    model = [(t, r) for t, label, r in done if label == MODEL and t.kind == 'study']
    on_whips = [r for t, label, r in done if label != MODEL and t.kind == 'study']
    never = [t.name for t, r in model if not r['hit']]
    acted = _same_whip_rule_cases(results)
    return [
        '### The first study (strike-protocol.md), as it stands', '',
        f'{len(targets)} targets, {len(whips)} whips, at 0.1 ms, the method before the '
        f'polish; {len(done)} of {len(results)} cases finished. On the model '
        f'{summary["model_hits"]} of {summary["model_cases"]} hit (median '
        f'{_fmt(summary["model_median_episodes"])} simulated episodes, planning median '
        f'{_fmt(summary["model_median_planning_s"])} s); on whips not the model '
        f'{summary["whip_hits"]} of {summary["whip_cases"]} (median '
        f'{_throws(summary["whip_median_throws"], strike_cases.MAX_THROWS)} throws, planning '
        f'median {_fmt(summary["whip_median_planning_s"])} s). The six study targets on the '
        f'model: {sum(r["hit"] for _, r in model)} of {len(model)} hit, '
        f'{sum(r["hit"] and r["throws"] == 1 for _, r in model)} at the first throw'
        f'{" (" + ", ".join(never) + " never)" if never else ""}; on the other whips '
        f'{sum(r["hit"] for r in on_whips)} of {len(on_whips)}. '
        f'{len(unreachable(targets, whips, cells))} pairs were unreachable.', '',
        'One rule was adopted after its judged cases began (strike-protocol.md, "Changed '
        'after the judged study began"): where the throws confirm the whip, BOBYQA about the '
        f'best throw. It came from judged cases and never ran on the tuning set; it acted in '
        f'{acted["whip"]} whip cases and {acted["model"]} model cases, of which '
        f'{acted["hit"]} ended in a hit. Planning times count a resumed case\'s planning '
        'before and after its stop.', '']


def _same_whip_rule_cases(results) -> dict:
    """Count the cases where a throw came straight after an identification (the rule)."""
    acted = {'whip': 0, 'model': 0, 'hit': 0}
    for _, label, r in results:
        if r is None:
            continue
        records = read_log(r['log'])[1]
        since, seen = [], False
        for record in records:
            if record.get('kind') == 'throw':
                seen |= bool(since) and all(p == 'identify' for p in since)
                since = []
            elif record.get('kind') == 'simulated':
                since.append(record['purpose'])
        if seen:
            acted['model' if label == MODEL else 'whip'] += 1
            acted['hit'] += bool(r['hit'])
    return acted


def cost_lines(log_dir: Path, atlas_path) -> list:
    """Return the cost table: everything simulated and thrown for the strike."""
    from whip_strike.atlas import Atlas
    meta = Atlas.read(atlas_path).meta
    rows = [('the atlas (`make atlas`)', meta['episodes'], 0, meta['wall_s'])]
    groups = [(f'first study, judged (logs/{STRIKE_DIR}/)', [log_dir / STRIKE_DIR]),
              ('first study, tuning', _tuning_dirs(log_dir, first=True)),
              ('superseded (logs/strike-superseded/)', [log_dir / 'strike-superseded']),
              ('second study, tuning', _tuning_dirs(log_dir, first=False))]
    groups += [(f'second study, {COLUMN_NAMES[c]} (logs/{d}/)', [log_dir / d])
               for c, d in STUDY2_DIRS.items()]
    rows += [(name, *_costs(directories)) for name, directories in groups]
    lines = ['### What the strike cost', '', '| what | simulated episodes | throws | planning '
             '(h) |', '|---|---|---|---|']
    for name, episodes, throws, seconds in rows:
        lines.append(f'| {name} | {episodes:,} | {throws:,} | {seconds / 3600:.2f} |')
    total = [sum(row[k] for row in rows) for k in (1, 2, 3)]
    lines.append(f'| all | {total[0]:,} | {total[1]:,} | {total[2] / 3600:.2f} |')
    return lines + ['', "The atlas's row counts its build's wall time as planning.", '']


def _tuning_dirs(log_dir: Path, first: bool) -> list:
    runs = sorted((log_dir / TUNING_DIR).glob('*/'))
    return [d for d in runs if d.name.startswith('study2') != first]


def _costs(directories) -> tuple:
    """Return (simulated episodes, throws, planning s) of the strike logs in `directories`."""
    from whip_strike.strike_log import read_strike
    episodes = throws = 0
    seconds = 0.0
    for directory in directories:
        for path in logs_in(directory):
            result = read_strike(path)
            episodes += result.simulated_episodes
            throws += result.throws
            seconds += result.planning_s
    return episodes, throws, seconds


def _tuning_lines(log_dir: Path) -> list:
    from dataclasses import asdict

    from whip_strike.planner import PlannerSettings
    adopted = asdict(PlannerSettings())
    lines = ['### How the settings were chosen', '',
             'On the tuning set only (the protocols): every run below is logged in '
             'logs/strike-tuning/RUN/.', '',
             '| run | settings (those not adopted) | what else changed | model: planned hits, '
             'median episodes | whips: cases hit, median throws, median episodes |',
             '|---|---|---|---|---|']
    for name, settings, summary in tuning_runs(log_dir):
        note = settings.pop('note')
        changed = {k: v for k, v in settings.items() if adopted.get(k) != v}
        lines.append(f'| {name} | {json.dumps(changed) if changed else "the adopted"} | '
                     f'{note} | {summary["model_hits"]}/{summary["model_cases"]}, '
                     f'{_fmt(summary["model_median_episodes"])} | '
                     f'{summary["whip_hits"]}/{summary["whip_cases"]}, '
                     f'{_fmt(summary["whip_median_throws"])}, '
                     f'{_fmt(summary["whip_median_episodes"])} |')
    return lines + ['']


def _margin(target, factors) -> float:
    """Return how far inside its whip's full reach a target lies (m; < 0 beyond it)."""
    return full_reach(factors) - math.dist((0, 0, 0), target.xyz)


def _episodes_to_hit(result) -> float:
    """Return a case's simulated episodes to its hit; a miss counts as more than any."""
    return result['simulated_episodes'] if result['hit'] else math.inf


def _median(values):
    return statistics.median(values) if values else None


def _throws(median, limit: int) -> str:
    """Return a median of throws, misses counted as more than `limit`."""
    if median is None:
        return '-'
    return f'> {limit}' if median > limit else f'{median:g}'


def _fmt(value) -> str:
    if value is None:
        return '-'
    return 'a miss' if math.isinf(value) else f'{round(value, 1):g}'
