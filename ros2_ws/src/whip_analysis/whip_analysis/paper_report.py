"""`whip paper`: regenerate every number of the study's analyses, beside the paper's."""
from pathlib import Path

import numpy as np
from whip_common.study import (
    N_JOINTS,
    PAPER_EVALUATIONS,
    TABLE1,
    TABLE1_L_STAR,
)
from whip_search.episode import EpisodeRunner
from whip_search.evaluation_log import compress_logs, log_exists
from whip_search.pool import Pool
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS

from .analysis import fit_plane
from .cells import numbers
from .job_log import logged_results
from .paper import (
    hand_path,
    impedance_contributions,
    load_search,
    PAPER_TABLE2,
    PARAMETER_NAMES,
    search_job,
    sensitivity_job,
    sensitivity_jobs,
    trace_episode,
)
from .plotting import plt
from .report import plot_log

TARGETS = (1, 2, 3, 4, 5, 6)
PARAMETER_TOLERANCE = 1e-3     # rad or s: a Table 1 row matches within this
PSD_TOLERANCE = 0.002          # m: a Table 2 PSD matches within this
NORMAL_TOLERANCE_DEG = 5.0     # a Table 2 plane normal matches within this angle


def run_searches(log_dir: Path, pool, report):
    """Each target's DIRECT-L search (or its saved log): {target: (evals, params, L*, hit)}."""
    log_dir.mkdir(parents=True, exist_ok=True)
    # The far targets take the most evaluations (target 6 all 600): start them first.
    missing = [t for t in reversed(TARGETS) if not log_exists(log_dir / f'target{t}.jsonl')]
    if missing:
        report(f'searching targets {missing} on {pool.workers} workers (target 6 takes all '
               '600 evaluations) ...')
        pool.run(search_job, [(t, log_dir / f'target{t}.jsonl') for t in missing])
    return {t: load_search(log_dir / f'target{t}.jsonl') for t in TARGETS}


def largest_difference(searches) -> float:
    """Return the largest difference of our Table 1 parameters to the paper's printed ones."""
    return max(abs(a - b) for t, (_, params, _, _) in searches.items()
               for a, b in zip(params, TABLE1[t]))


def table1_section(searches):
    lines = ['## Table 1: optimal movements (DIRECT-L, in-process)', '',
             '| target | evaluations (paper) | our parameters | largest difference to Table 1 '
             '| L* ours / paper (m) | verdict |', '|---|---|---|---|---|---|']
    verdicts = []
    for t, (evals, params, l_star, hit) in searches.items():
        diff = max(abs(a - b) for a, b in zip(params, TABLE1[t]))
        same_l = round(l_star, 3) == TABLE1_L_STAR[t]
        paper_evals = PAPER_EVALUATIONS.get(t)
        evals_ok = paper_evals is None or evals == paper_evals
        verdict = 'matches' if diff <= PARAMETER_TOLERANCE and same_l and evals_ok else 'differs'
        verdicts.append(verdict)
        lines.append(f'| {t} | {evals} ({paper_evals or "not stated"}) | {numbers(params)} | '
                     f'{diff:.4f} | {l_star:.4f} / {TABLE1_L_STAR[t]:.3f} | {verdict} |')
    largest = largest_difference(searches)
    lines += ['', f'{verdicts.count("matches")} of {len(verdicts)} rows match (parameters '
              f'within {PARAMETER_TOLERANCE:g}, L* to 3 decimals, the evaluation counts the '
              'paper states). Parameters are q0i (J1..J4), q0f (J1..J4) in rad and D in s. '
              'The paper prints DIRECT-L grid values rounded to 3 decimals; the largest '
              f'difference here is {largest:.1e}.', '']
    return lines


def table2_rows(traces) -> list:
    """(target, PSD, normal, angle to the paper's normal in degrees) per trace."""
    rows = []
    for t, trace in traces.items():
        _, normal, psd = fit_plane(hand_path(trace))
        paper_normal = PAPER_TABLE2[t][1]
        cosine = abs(np.dot(normal, paper_normal) / np.linalg.norm(paper_normal))
        rows.append((t, psd, normal, float(np.degrees(np.arccos(min(1.0, cosine))))))
    return rows


def table2_problems(target, psd, normal, angle) -> list:
    """Return what keeps a Table 2 row from matching the paper's (empty: it matches)."""
    paper_psd, paper_normal, _ = PAPER_TABLE2[target]
    problems = []
    if abs(psd - paper_psd) > PSD_TOLERANCE:
        problems.append(f'PSD by {abs(psd - paper_psd) * 100:.1f} cm')
    if angle > NORMAL_TOLERANCE_DEG:
        same_size = np.allclose(np.abs(normal), np.abs(paper_normal), atol=0.005)
        problems.append(f'normal by {angle:.0f} deg' +
                        (' (same |components|: one sign flipped)' if same_size else ''))
    return problems


def table2_verdict(rows) -> str:
    """Return the verdict over Table 2's rows, from the rows."""
    differing = [(t, table2_problems(t, psd, normal, angle)) for t, psd, normal, angle in rows]
    differing = [(t, p) for t, p in differing if p]
    head = (f'{len(rows) - len(differing)} of {len(rows)} rows match (PSD within '
            f'{PSD_TOLERANCE * 1000:.0f} mm and plane normal within {NORMAL_TOLERANCE_DEG:g} '
            'deg)')
    if not differing:
        return head + '.'
    return head + '; ' + '; '.join(f'target {t} differs: {", ".join(p)}'
                                   for t, p in differing) + '.'


def table2_section(traces):
    lines = ['## Table 2: planarity of the optimal hand paths (60 Hz, 0..D)', '',
             '| target | PSD ours / paper (m) | normal ours | normal paper '
             '| angle between normals '
             '| verdict |', '|---|---|---|---|---|---|']
    rows = table2_rows(traces)
    for t, psd, normal, angle in rows:
        paper_psd, paper_normal, _ = PAPER_TABLE2[t]
        problems = table2_problems(t, psd, normal, angle)
        verdict = 'matches' if not problems else 'differs: ' + ', '.join(problems)
        lines.append(f'| {t} | {psd:.3f} / {paper_psd:.3f} | {numbers(normal)} | '
                     f'{numbers(paper_normal)} | {angle:.1f} deg | {verdict} |')
    lines += ['', f'Verdict: {table2_verdict(rows)} A plane normal has no '
              'sign, so normals are compared by the angle between the lines; where only one '
              "component's sign differs while every magnitude agrees to 5e-3, the paper's "
              "entry most likely carries a sign slip. The paper's centroids are in a frame it "
              'does not state (they lie within 0.25 m of the shoulder, the hand path does not), '
              'so they are not compared.', '']
    return lines


def figure8_section(traces, out_dir):
    contributions = {t: impedance_contributions(tr) for t, tr in traces.items()}
    joint = {t: c[0] for t, c in contributions.items()}
    task = {t: c[1] for t, c in contributions.items()}
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
    width = 0.13
    for k, t in enumerate(traces):
        axes[0].bar(np.arange(N_JOINTS) + k * width, joint[t], width, label=f'T{t}')
        axes[1].bar(np.arange(3) + k * width, task[t], width, label=f'T{t}')
    axes[0].set(xticks=np.arange(N_JOINTS) + 2.5 * width,
                xticklabels=[f'v{i}' for i in range(1, N_JOINTS + 1)],
                title='joint space: eigenmovements of Kq (ascending)', ylabel='contribution')
    axes[1].set(xticks=np.arange(3) + 2.5 * width, xticklabels=[f'v{i}' for i in range(1, 4)],
                title='task space: eigenvectors of Kp (ascending)')
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / 'figure8-contributions.png', dpi=110)
    plt.close(fig)
    lines = ['## Figure 8: contributions of the impedance eigenvectors', '',
             '![contributions](figure8-contributions.png)', '',
             '| target | joint space (v1..v4) | largest | task space (v1..v3) | largest '
             '| verdict |',
             '|---|---|---|---|---|---|']
    for t in traces:
        j, k = int(np.argmax(joint[t])) + 1, int(np.argmax(task[t])) + 1
        verdict = 'matches' if j == 1 and k == 1 else 'differs'
        lines.append(f'| {t} | {numbers(joint[t], 2)} | v{j} | {numbers(task[t], 2)} | v{k} '
                     f'| {verdict} |')
    lines += ['', 'Paper: for every target the most compliant direction (v1, smallest '
              'eigenvalue) contributes most, in joint space (weights of q0 - q) and in task '
              'space (hand velocity). Task-space weights are in m/s summed over samples at the '
              'control rate, joint-space ones in rad; only the ranking is compared.', '']
    return lines


def figure7_section(best_params, deviations, out_dir):
    _plot_sensitivity(best_params, deviations, out_dir / 'figure7-sensitivity.png')
    lines = ['## Figure 7: sensitivity of a hit to each parameter', '',
             '![sensitivity](figure7-sensitivity.png)', '',
             'Smallest deviation down / up (other parameters at the optimum) that turns the hit '
             'into a miss, to 1e-3 (rad or s); "none" = no miss before the search bound.', '',
             '| target | ' + ' | '.join(PARAMETER_NAMES) + ' |', '|---' * 10 + '|']
    for t in best_params:
        lines.append(f'| {t} | ' + ' | '.join(
            f'{_deviation(deviations[(t, i, False)])} / {_deviation(deviations[(t, i, True)])}'
            for i in range(9)) + ' |')
    d_windows = {t: (deviations[(t, 8, False)], deviations[(t, 8, True)]) for t in best_params}
    narrowest = min(range(9), key=lambda i: np.median([
        min(x for x in (deviations[(t, i, False)], deviations[(t, i, True)], 9.0) if x is not None)
        / (UPPER_BOUNDS[i] - LOWER_BOUNDS[i]) for t in best_params]))

    def smallest(t):
        found = {i: min(d for d in (deviations[(t, i, False)], deviations[(t, i, True)], 9.0)
                        if d is not None) for i in range(9)}
        least = min(found.values())
        return '/'.join(PARAMETER_NAMES[i] for i, d in found.items() if d == least)

    lines += ['', 'Parameter with the smallest deviation to a miss, in the numbers as they stand '
              '(rad for angles, s for D): '
              + ', '.join(f'T{t} {smallest(t)}' for t in best_params) + '.']
    lines += ['', f'Most sensitive parameter by the median (over targets) of the smallest miss '
              f'deviation relative to its search range: **{PARAMETER_NAMES[narrowest]}**. Paper: '
              'the duration D, with 10 ms (targets 4, 5) to 40 ms (target 3) of error missing. '
              'Ours, D down / up (s, as in the table): '
              + ', '.join(f'T{t} {_deviation(a)}/{_deviation(b)}'
                          for t, (a, b) in d_windows.items()) + '. '
              'Angles and durations have different units, so "most sensitive" depends on the '
              'yardstick; the table gives every interval.', '']
    return lines


def _plot_sensitivity(best_params, deviations, path) -> None:
    """Plot each parameter's optimum and the range that still hits, per target."""
    fig, axes = plt.subplots(3, 3, figsize=(11, 9))
    fig.suptitle('optimum (dot) and the range that still hits (bar) inside the search range '
                 '(grey)', fontsize=10)
    for t, params in best_params.items():
        for i in range(9):
            down, up = deviations[(t, i, False)], deviations[(t, i, True)]
            ax = axes.flat[i]
            ax.bar(t, UPPER_BOUNDS[i] - LOWER_BOUNDS[i], bottom=LOWER_BOUNDS[i], color='0.85')
            low = params[i] - (down if down is not None else params[i] - LOWER_BOUNDS[i])
            high = params[i] + (up if up is not None else UPPER_BOUNDS[i] - params[i])
            ax.errorbar(t, params[i], yerr=[[params[i] - low], [high - params[i]]], fmt='k.',
                        capsize=3)
            unit = 's' if i == 8 else 'rad'
            ax.set_title(f'{PARAMETER_NAMES[i]} ({unit})', fontsize=9)
            ax.set(xlabel='target', ylabel=f'value ({unit})', xticks=list(best_params))
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _deviation(value) -> str:
    """Return a deviation to a miss as the table and the text both print it (rounded once)."""
    return 'none' if value is None else f'{value:.3f}'


def write_report(out_dir, workers: int = 2, sensitivity: bool = True, report=print) -> Path:
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with Pool(workers) as pool:
        searches = run_searches(out_dir / 'logs', pool, report)
        for t in TARGETS:
            plot_log(out_dir / 'logs' / f'target{t}.jsonl', out_dir / f'figure2-target{t}.png')
        # As in the paper, the analyses use Table 1's printed parameters ("the movements were
        # generated from the movement parameters of Table 1"); ours differ by < 5e-4.
        runner = EpisodeRunner()
        traces = {t: trace_episode(runner, TABLE1[t], t) for t in TARGETS}
        lines = ["# The study's analyses, regenerated", '',
                 'Made by `whip paper` (MuJoCo 4.0.1, NLopt 2.11); each number beside the '
                 "paper's (Nah et al., iScience 2023), with a verdict per row.", '']
        lines += table1_section(searches)
        lines += ['Figure 2 (L* against evaluation): ' + ', '.join(
            f'[target {t}](figure2-target{t}.png)' for t in TARGETS) + '.', '']
        printed_psd = fit_plane(hand_path(traces[3]))[2]
        unrounded_psd = fit_plane(hand_path(trace_episode(runner, searches[3][1], 3)))[2]
        lines += ['The analyses below use the movements of Table 1 as printed, as the paper '
                  'did. Whip strikes are sensitive enough that our unrounded search results '
                  f'(within {largest_difference(searches):.1e}) give slightly different paths: '
                  f"target 3's PSD is {unrounded_psd:.3f} m with them against "
                  f'{printed_psd:.3f} m with the printed values.', '']
        lines += table2_section(traces)
        lines += figure8_section(traces, out_dir)
        if sensitivity:
            best = {t: list(TABLE1[t]) for t in TARGETS if searches[t][3]}
            jobs = sensitivity_jobs(best)
            report(f'sensitivity: {len(jobs)} one-sided searches on {pool.workers} workers ...')
            results = logged_results(out_dir / 'logs' / 'sensitivity.jsonl',
                                     pool.run, sensitivity_job, jobs)
            deviations = {(t, i, up): d for (t, _, i, up), d in zip(jobs, results)}
            lines += figure7_section(best, deviations, out_dir)
    path = out_dir / 'README.md'
    path.write_text('\n'.join(lines))
    compress_logs(out_dir / 'logs')            # every search and analysis is finished
    report(f'wrote {path}')
    return path
