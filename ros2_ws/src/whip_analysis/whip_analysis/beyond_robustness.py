"""
`whip beyond`, sections 4, 5 and 7: the new strikes' planarity, duration windows and robustness.

Each section's episodes are worker jobs whose results are kept in a job log
(logs/durations.jsonl, planes.jsonl, perturbed.jsonl; job_log.py), so that the report
written again simulates nothing.
"""
from dataclasses import replace
import math
from pathlib import Path
import statistics

import numpy as np
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_search.pool import episode_runner
from whip_search.primitives import LOWER_BOUNDS, primitive, primitive_of, UPPER_BOUNDS

from . import beyond
from .analysis import fit_plane, miss_deviation
from .cells import numbers, OPTIMISER_LABELS, slug
from .paper import hand_path, SENSITIVITY_RESOLUTION, SENSITIVITY_STEP, trace_episode
from .plotting import plt


def new_strikes(study, target6):
    """{label: (Movement, target)}: per target CMA-ES's earliest hit, and target 6's."""
    strikes = {}
    for t in beyond.TARGETS:
        runs = study.runs(t, 'cma-es')
        hits = [(study.result(r).first_hit, r) for r in runs if study.result(r).first_hit]
        if hits:
            _, run = min(hits, key=lambda h: h[0])
            strikes[f'T{t} CMA-ES s{run.seed}'] = (
                Movement.from_params(study.result(run).best_params), t)
    if target6 is not None and all(m != target6[1] for m, _ in strikes.values()):
        run, movement = target6
        strikes[f'T6 stored ({run.primitive}, {OPTIMISER_LABELS[run.optimiser]} '
                f's{run.seed})'] = (movement, 6)
    for name in beyond.RICHER_PRIMITIVES:
        runs = [r for r in study.all_runs if r.target == 6 and r.primitive == name]
        hits = [(study.result(r).first_hit, r) for r in runs if study.result(r).first_hit]
        if hits:
            _, run = min(hits, key=lambda h: h[0])
            strikes[f'T6 {name} {OPTIMISER_LABELS[run.optimiser]} s{run.seed}'] = (
                primitive(name).movement(study.result(run).best_params), 6)
    return strikes


def duration_job(job):
    """Worker job: the smallest change of D (the first submovement's) that misses."""
    runner = episode_runner()
    movement_json, target, upward = job
    movement = Movement.from_json(movement_json)
    xyz = target_position(target)

    def hits(value):
        return runner.run(replace(movement, duration=value), xyz).hit

    bound = UPPER_BOUNDS[-1] if upward else LOWER_BOUNDS[-1]
    return miss_deviation(hits, movement.duration, bound, SENSITIVITY_STEP[-1],
                          SENSITIVITY_RESOLUTION)


def plane_job(job):
    """Worker job: (movement JSON, target) -> (plane normal, PSD) of the hand path."""
    runner = episode_runner()
    movement, target = job
    _, normal, psd = fit_plane(hand_path(trace_episode(runner, Movement.from_json(movement),
                                                       target)))
    return [float(v) for v in normal], float(psd)


def strikes_section(study, strikes: dict):
    table1 = {f'T{t} Table 1': (Movement.from_params(TABLE1[t]), t)
              for t in beyond.TARGETS if t != 6}          # Table 1's hits
    everything = {**table1, **strikes}
    jobs = [(m.to_json(), t, up) for m, t in everything.values() for up in (False, True)]
    study.report(f'duration sensitivity: {len(jobs)} one-sided searches ...')
    windows = study.logged('durations', duration_job, jobs)
    planes = study.logged('planes', plane_job, [(m.to_json(), t) for m, t in everything.values()])
    lines = ["## 4. The new strikes beside Table 1's: planarity and duration sensitivity", '',
             "Hand path sampled at 60 Hz over the movement (0..D, or to the last submovement's "
             'end); PSD is the RMS distance to the best-fit plane. D window: the smallest '
             'decrease / increase of D that turns the hit into a miss (ms, to 1 ms).', '',
             '| strike | parameters | PSD (m) | plane normal | D down / up (ms) |',
             '|---|---|---|---|---|']
    for k, (label, (movement, t)) in enumerate(everything.items()):
        normal, psd = planes[k]
        down, up = windows[2 * k], windows[2 * k + 1]
        lines.append(f'| {label} | {numbers(movement.numbers)} | {psd:.3f} | {numbers(normal)} | '
                     f'{_ms(down)} / {_ms(up)} |')
    lines.append('')
    return lines, everything


def _ms(value):
    return 'none' if value is None else f'{value * 1000:.0f}'


def robustness_section(study, movements: dict, out_dir: Path):
    """Every strike re-scored on perturbed whips; returns {label: joint hit rate}."""
    single = beyond.one_at_a_time_models()
    joint = beyond.joint_models(beyond.JOINT_MODELS)
    jobs = beyond.robustness_jobs(movements, [('nominal', {})] + single + joint)
    study.report(f'robustness: {len(jobs)} perturbed episodes ...')
    scores = study.logged('perturbed', beyond.perturbed_job, [j[2] for j in jobs])
    table = {}
    for (key, label, _), score in zip(jobs, scores):
        table.setdefault(key, {})[label] = score
    lines = ['## 5. Robustness: the strikes on whips that differ from the model', '',
             "Each strike re-scored with the whip's node mass, joint stiffness, joint damping "
             f'or link length scaled by {", ".join(map(str, beyond.ONE_AT_A_TIME))} one at a '
             'time, and on '
             f'{beyond.JOINT_MODELS} whips with all four scaled at once (uniform in '
             f'1 +- {beyond.JOINT_RANGE}, seed {beyond.JOINT_SEED}). The controller keeps the '
             'nominal model (its gravity compensation does not know the real whip). Cells of '
             'the one-at-a-time columns: hits out of the scalings.', '',
             '| strike | nominal L* (m) | ' + ' | '.join(beyond.PERTURBED) + ' | joint whips '
             'hit, of those that can reach (95% interval) | out of reach '
             '| joint L* median / max, of those that can reach (m) |',
             '|---' * (len(beyond.PERTURBED) + 5) + '|']
    joint_rates = {}             # of the strikes that hit the nominal whip
    for key, results in table.items():
        target = movements[key][1]
        cells = [f'{sum(results[f"{n} x{f}"][1] for f in beyond.ONE_AT_A_TIME)}/'
                 f'{len(beyond.ONE_AT_A_TIME)}' for n in beyond.PERTURBED]
        reach = [results[label] for label, f in joint if beyond.reachable(target, f)]
        if results['nominal'][1]:
            joint_rates[key] = beyond.hit_rate(reach)
        lines.append(f'| {key} | {results["nominal"][0]:.3f} | ' + ' | '.join(cells)
                     + f' | {_rate(reach)} | {len(joint) - len(reach)} | {_l_spread(reach)} |')
    _plot_robustness(table, single, out_dir / 'robustness.png')
    lines += ['', '![hit or miss per strike and model](robustness.png)', '']
    lines += reach_lines(joint)
    return lines, table, joint_rates


def _l_spread(scores) -> str:
    """'median / max' of the L* of (L*, hit) scores, or '-' if none."""
    if not scores:
        return '-'
    values = [score[0] for score in scores]
    return f'{statistics.median(values):.3f} / {max(values):.3f}'


def _rate(scores) -> str:
    """'k/n (p%, interval)' of (L*, hit) scores."""
    hits = sum(1 for _, hit in scores if hit)
    if not scores:
        return 'none can reach'
    low, high = beyond.wilson_interval(hits, len(scores))
    return f'{hits}/{len(scores)} ({hits / len(scores):.0%}, {low:.0%}-{high:.0%})'


def _plot_robustness(table, single, path):
    labels = list(table)
    columns = [label for label, _ in single]
    grid = np.array([[table[k][c][1] for c in columns] for k in labels], float)
    fig, ax = plt.subplots(figsize=(10, 0.35 * len(labels) + 2))
    ax.imshow(grid, cmap='RdYlGn', vmin=0, vmax=1, aspect='auto')
    ax.set_xticks(range(len(columns)), columns, rotation=60, ha='right', fontsize=7)
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    ax.set_title('hit (green) or miss (red) with one whip parameter scaled', fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def robust_search_section(study, movements: dict, table: dict, joint_rates: dict):
    """
    Return a robust search for the most fragile nominal hits; compared on held-out models.

    `table` holds section 5's scores ({strike: {model label: (L*, hit)}}), the nominal
    movements' rows.
    """
    fragile = sorted((rate, key) for key, rate in joint_rates.items() if rate < 1.0)[:2]
    lines = ['## 7. Robust strikes: searching for the movement that hits the most whips', '',
             f'For the {len(fragile)} most fragile strikes: CMA-ES (seed 1, step '
             f'{beyond.ROBUST_STEP} of the range) from the nominal movement, minimising the '
             f'mean L* over {beyond.ROBUST_MODELS} jointly perturbed training whips (seed '
             f'{beyond.ROBUST_SEED}), {beyond.ROBUST_BUDGET} evaluations of '
             f'{beyond.ROBUST_MODELS} episodes. Both movements are then scored on the '
             f'{beyond.JOINT_MODELS} held-out joint whips of section 5 and the nominal one.', '',
             '| strike | movement | nominal whip | held-out whips hit, of those that can reach '
             '(95% interval) | L* median / max, of those (m) |', '|---|---|---|---|---|']
    if not fragile:
        return lines + ['No strike missed a perturbed whip.', '']
    jobs = []
    for _, key in fragile:
        movement, target = movements[key]
        family = primitive_of(movement)
        jobs.append((target, family.vector(movement), family.name,
                     str(study.log_dir / f'robust-{slug(key)}.jsonl'),
                     *beyond.robust_search_settings()))
    study.report(f'robust search for {", ".join(k for _, k in fragile)} ...')
    logs = study.pool.run(beyond.robust_search_job, jobs)
    robust_params, verdicts = [], []
    for (_, key), (target, _, name, *_), log in zip(fragile, jobs, logs):
        best = beyond.read_run(log)[0]
        robust_params.append(f'{key}: {numbers(best.best_params)}')
        rows, verdict = _robust_rows(study, key, target, primitive(name).movement(
            best.best_params), table[key])
        lines += rows
        verdicts.append(verdict)
    lines += ['', 'Against its nominal movement: ' + '; '.join(verdicts) + '. The robust '
              'movements: ' + '; '.join(robust_params) + '.', '']
    return lines


def _robust_rows(study, key, target, robust, nominal_scores) -> tuple:
    """Return the two rows (nominal, robust) of one strike, and what the robust one did."""
    joint = beyond.joint_models(beyond.JOINT_MODELS)
    scores = study.logged('perturbed', beyond.perturbed_job,
                          [(robust.to_json(), target, f) for f in [{}] + [f for _, f in joint]])
    nominal = [nominal_scores['nominal']] + [nominal_scores[label] for label, _ in joint]
    reach = [beyond.reachable(target, f) for _, f in joint]
    rows, hits = [], {}
    for label, (on_nominal, *held_out) in (('nominal', nominal), ('robust', scores)):
        reachable = [s for s, ok in zip(held_out, reach) if ok]
        hits[label] = (sum(1 for _, hit in reachable if hit), bool(on_nominal[1]))
        rows.append(f'| {key} | {label} | {"hit" if on_nominal[1] else "miss"} '
                    f'(L* {on_nominal[0]:.3f}) | {_rate(reachable)} | {_l_spread(reachable)} |')
    kept = 'keeps' if hits['robust'][1] else 'loses'
    return rows, (f'{key} {hits["nominal"][0]} -> {hits["robust"][0]} held-out whips hit, '
                  f'and {kept} the hit on the nominal whip')


def reach_lines(models) -> list:
    """Return the reach limit, computed: which perturbed whips can reach which targets."""
    nominal = beyond.full_reach()
    shortest = min(beyond.full_reach(f) for _, f in models)
    far = math.dist((0, 0, 0), target_position(4))
    arm = beyond.full_reach({'link_length': 0.0})            # a whip of no length
    shortest_link = (far - beyond.HIT_DISTANCE - arm) / (nominal - arm)
    lines = [f'Reach: arm plus whip fully extended is {nominal:.3f} m for the model; a hit '
             f"needs a node centre within {beyond.HIT_DISTANCE} m of the target's, so a target "
             f'at distance R is out of reach for any movement when the full reach is below '
             f'R - {beyond.HIT_DISTANCE} m. The far targets lie at {far:.3f} m: links shorter '
             f"than {shortest_link:.4f} of the model's cannot reach them."]
    unreachable = {t: sum(not beyond.reachable(t, f) for _, f in models) for t in beyond.TARGETS}
    lines[-1] += (f' Of the {len(models)} joint whips (full reach {shortest:.3f}-'
                  f'{max(beyond.full_reach(f) for _, f in models):.3f} m), the number out of '
                  'reach per target: ' + ', '.join(f'T{t} {n}' for t, n in unreachable.items())
                  + '. Hit rates below count only the whips that can reach the target; the '
                  'others are shown apart.')
    return lines + ['']
