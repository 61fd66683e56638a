"""`whip beyond`: the paper's open questions on its own model, as docs/beyond/README.md."""
import statistics
import time
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from whip_common.movement import Movement  # noqa: E402
from whip_optimizer.episode import EpisodeRunner  # noqa: E402
from whip_optimizer.primitives import (LOWER_BOUNDS, UPPER_BOUNDS, primitive,  # noqa: E402
                                       primitive_of)
from whip_optimizer.search import STOCHASTIC  # noqa: E402
from whip_common.targets import target_position  # noqa: E402
from whip_optimizer.workers import EpisodePool  # noqa: E402

from . import beyond  # noqa: E402
from .analysis import fit_plane, miss_deviation  # noqa: E402
from .paper import SENSITIVITY_RESOLUTION, SENSITIVITY_STEP, hand_path, trace_episode  # noqa: E402
from whip_common.study import TABLE1  # noqa: E402

OPTIMISER_LABELS = {'direct-l': 'DIRECT-L', 'cma-es': 'CMA-ES', 'crs2-lm': 'CRS2-LM'}
MOVEMENT_FILE = 'target6-movement.json'


def _fmt(values, digits=3):
    return ' '.join(f'{v:.{digits}f}' for v in values)


def _spread(values, digits=0):
    """'median [min-max]' of a list, or '-' if empty."""
    if not values:
        return '-'
    form = f'{{:.{digits}f}}'
    median = form.format(statistics.median(values))
    return median if len(values) == 1 else \
        f'{median} [{form.format(min(values))}-{form.format(max(values))}]'


class Study:
    """The study's runs, read from (or written into) a log directory."""

    def __init__(self, out_dir: Path, paper_logs: Path, pool, report):
        self.out_dir, self.paper_logs, self.pool, self.report = out_dir, paper_logs, pool, report
        self.log_dir = out_dir / 'logs'
        self._records = {}
        self.all_runs = ([beyond.Run(t, 'direct-l', 1, 'single', beyond.DIRECT_L_BUDGET)
                          for t in beyond.TARGETS]
                         + beyond.optimiser_runs() + beyond.primitive_runs())

    def runs(self, target, optimiser, primitive_name='single'):
        """The study's runs of one target, optimiser and primitive (one per seed)."""
        return [r for r in self.all_runs if (r.target, r.optimiser, r.primitive)
                == (target, optimiser, primitive_name)]

    def log(self, run: beyond.Run) -> Path:
        if run.optimiser == 'direct-l' and run.primitive == 'single':
            return self.paper_logs / f'target{run.target}.jsonl'
        return self.log_dir / f'{run.name}.jsonl'

    def search(self, runs) -> None:
        """Run (or resume) every run whose log is not complete, the longest first."""
        self.log_dir.mkdir(parents=True, exist_ok=True)
        todo = [(r, self.log(r)) for r in runs if not beyond.log_complete(self.log(r), r.budget)]
        if todo:
            todo.sort(key=lambda job: (-job[0].budget, -job[0].target))
            self.report(f'{len(todo)} searches on {self.pool.workers} workers ...')
            self.pool.starmap_runner(beyond.search_job, todo)

    def records(self, run: beyond.Run) -> list:
        """The evaluations a run's log holds, read once (after the searches)."""
        path = self.log(run)
        if path not in self._records:
            self._records[path] = beyond.read_run(path)[1]
        return self._records[path]

    def result(self, run: beyond.Run, budget=None) -> beyond.RunResult:
        return beyond.summarise(self.records(run)[:budget or run.budget])


def machine_time(study: Study):
    """How many episodes the study's searches took and their summed wall time."""
    records = [r for run in study.all_runs for r in study.records(run)]
    hours = sum(r.get('wall_s', 0.0) for r in records) / 3600
    return [f'The searches: {len(study.all_runs)} runs, {len(records)} episodes, '
            f"{hours:.2f} h of episode wall time (summed over the workers; DIRECT-L's "
            "single-primitive runs are the paper reproduction's). The analyses after them "
            'take minutes.', '']


def optimiser_section(study: Study, out_dir: Path):
    lines = ['## 1. Evaluations to the first hit, per optimiser (single primitive)', '',
             f'Budget {beyond.BUDGET} evaluations per stochastic search, seeds '
             f'{", ".join(map(str, beyond.SEEDS))}; DIRECT-L is deterministic (one run, its '
             f"log is the paper reproduction's, docs/paper/logs, read to {beyond.BUDGET} and "
             f'to its own {beyond.DIRECT_L_BUDGET}). "first hit" is the median [range] over '
             'the seeds that hit; "best L*" the median [range] over seeds of the best L* within '
             'the budget.', '',
             '| target | DIRECT-L first hit | DIRECT-L best L* at 200 / 600 (m) '
             '| CMA-ES hits | CMA-ES first hit | CMA-ES best L* (m) '
             '| CRS2-LM hits | CRS2-LM first hit | CRS2-LM best L* (m) |',
             '|---|---|---|---|---|---|---|---|---|']
    first_hits = {}
    for t in beyond.TARGETS:
        direct, = study.runs(t, 'direct-l')
        full = study.result(direct)
        at_budget = study.result(direct, beyond.BUDGET)
        first_hits[(t, 'direct-l')] = [full.first_hit] if full.first_hit else []
        cells = [str(full.first_hit or f'none in {full.evaluations}'),
                 f'{at_budget.best_l_star:.3f} / {full.best_l_star:.3f}']
        for optimiser in STOCHASTIC:
            results = [study.result(r, beyond.BUDGET) for r in study.runs(t, optimiser)]
            hits = [r.first_hit for r in results if r.first_hit]
            first_hits[(t, optimiser)] = hits
            cells += [f'{len(hits)}/{len(results)}', _spread(hits),
                      _spread([r.best_l_star for r in results], 3)]
        lines.append(f'| {t} | ' + ' | '.join(cells) + ' |')
    _plot_first_hits(first_hits, out_dir / 'first-hits.png')
    lines += ['', '![evaluations to the first hit](first-hits.png)', '']
    return lines


def _plot_first_hits(first_hits, path):
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for k, optimiser in enumerate(('direct-l', *STOCHASTIC)):
        xs, ys = [], []
        for t in beyond.TARGETS:
            hits = first_hits[(t, optimiser)]
            xs += [t + (k - 1) * 0.22] * len(hits)
            ys += hits
        ax.plot(xs, ys, 'o' if optimiser != 'direct-l' else 'kx', ms=6, alpha=0.75,
                label=OPTIMISER_LABELS[optimiser])
    ax.axhline(beyond.BUDGET, color='0.6', ls=':', label=f'stochastic budget ({beyond.BUDGET})')
    ax.set(yscale='log', xlabel='target', ylabel='evaluations to the first hit',
           xticks=list(beyond.TARGETS),
           title='first hit per seed (a missing dot: no hit within the budget)')
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def target6_section(study: Study, out_dir: Path):
    """Target 6 per primitive and optimiser; stores the simplest hitting movement."""
    lines = ['## 2. Target 6: is a single primitive sufficient?', '',
             'The paper: "a single primitive movement may not be sufficient to reach all '
             'targets"; DIRECT-L ended target 6 at L* = 0.102 m after 600 evaluations. The '
             "single primitive is searched as in section 1 (CMA-ES with DIRECT-L's budget "
             'here), the richer ones by DIRECT-L and by CMA-ES (seeds '
             f'{", ".join(map(str, beyond.PRIMITIVE_SEEDS))}); "best L* at '
             f'{beyond.BUDGET}" compares the primitives at one budget.', '',
             '| primitive (parameters) | optimiser | budget | hits | first hit | best L* (m) '
             f'| best L* at {beyond.BUDGET} (m) |', '|---|---|---|---|---|---|---|']
    hitting = []          # (parameters, first hit, run)
    for name in ('single', *beyond.RICHER_PRIMITIVES):
        size = primitive(name).size
        for optimiser in ('direct-l', *STOCHASTIC):
            runs = study.runs(6, optimiser, name)
            if not runs:
                continue            # CRS2-LM on richer primitives: see primitive_runs
            results = [study.result(r) for r in runs]
            hits = [r.first_hit for r in results if r.first_hit]
            hitting += [(size, r.first_hit, run) for r, run in zip(results, runs) if r.first_hit]
            early = [study.result(r, beyond.BUDGET).best_l_star for r in runs]
            lines.append(f'| {name} ({size}) | {OPTIMISER_LABELS[optimiser]} | '
                         f'{runs[0].budget} | {len(hits)}/{len(results)} | {_spread(hits)} | '
                         f'{_spread([r.best_l_star for r in results], 3)} | '
                         f'{_spread(early, 3)} |')
    lines.append('')
    if not hitting:
        lines += ['No movement hit target 6 within these budgets.', '']
        return lines, None
    size, first, run = min(hitting, key=lambda h: (h[0], h[1]))
    params = study.result(run).best_params
    movement = primitive(run.primitive).movement(params)
    beyond.write_movement(out_dir / MOVEMENT_FILE, movement,
                          f'target 6, {run.primitive} primitive, found by '
                          f'{OPTIMISER_LABELS[run.optimiser]} (seed {run.seed}) at evaluation '
                          f'{first}; score it with whip episode --target 6 --movement FILE')
    verdict = ('**a single primitive is sufficient for target 6**' if run.primitive == 'single'
               else 'target 6 needs more than the single primitive within these budgets')
    lines += [f'Verdict: {verdict}. The simplest hit ({size} parameters) is {run.primitive}, '
              f'found by {OPTIMISER_LABELS[run.optimiser]} seed {run.seed} at evaluation '
              f'{first}, stored in [{MOVEMENT_FILE}]({MOVEMENT_FILE}):', '',
              f'    {_fmt(movement.numbers)}', '',
              '```sh', f'whip episode --target 6 --movement docs/beyond/{MOVEMENT_FILE} --json',
              '```', '']
    return lines, (run, movement)


def new_strikes(study: Study, target6):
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


def duration_job(runner, job):
    """Worker job: the smallest change of D (the first submovement's) that misses."""
    movement_json, target, upward = job
    movement = Movement.from_json(movement_json)
    xyz = target_position(target)

    def hits(value):
        return runner.run(replace(movement, duration=value), xyz).hit

    bound = UPPER_BOUNDS[-1] if upward else LOWER_BOUNDS[-1]
    return miss_deviation(hits, movement.duration, bound, SENSITIVITY_STEP[-1],
                          SENSITIVITY_RESOLUTION)


def strikes_section(study: Study, strikes: dict):
    table1 = {f'T{t} Table 1': (Movement.from_params(TABLE1[t]), t)
              for t in beyond.TARGETS if t != 6}          # Table 1's hits
    everything = {**table1, **strikes}
    runner = EpisodeRunner()
    jobs = [(m.to_json(), t, up) for m, t in everything.values() for up in (False, True)]
    study.report(f'duration sensitivity: {len(jobs)} one-sided searches ...')
    windows = study.pool.starmap_runner(duration_job, jobs)
    lines = ["## 3. The new strikes beside Table 1's: planarity and duration sensitivity", '',
             "Hand path sampled at 60 Hz over the movement (0..D, or to the last submovement's "
             'end); PSD is the RMS distance to the best-fit plane. D window: the smallest '
             'decrease / increase of D that turns the hit into a miss (ms, to 1 ms).', '',
             '| strike | parameters | PSD (m) | plane normal | D down / up (ms) |',
             '|---|---|---|---|---|']
    for k, (label, (movement, t)) in enumerate(everything.items()):
        _, normal, psd = fit_plane(hand_path(trace_episode(runner, movement, t)))
        down, up = windows[2 * k], windows[2 * k + 1]
        lines.append(f'| {label} | {_fmt(movement.numbers)} | {psd:.3f} | {_fmt(normal)} | '
                     f'{_ms(down)} / {_ms(up)} |')
    lines.append('')
    return lines, everything


def _ms(value):
    return 'none' if value is None else f'{value * 1000:.0f}'


def robustness_section(study: Study, movements: dict, out_dir: Path):
    """Every strike re-scored on perturbed whips; returns {label: joint hit rate}."""
    single = beyond.one_at_a_time_models()
    joint = beyond.joint_models(beyond.JOINT_MODELS)
    jobs = beyond.robustness_jobs(movements, [('nominal', {})] + single + joint)
    study.report(f'robustness: {len(jobs)} perturbed episodes ...')
    scores = study.pool.starmap_runner(beyond.perturbed_job, [j[2] for j in jobs])
    table = {}
    for (key, label, _), score in zip(jobs, scores):
        table.setdefault(key, {})[label] = score
    lines = ['## 4. Robustness: the strikes on whips that differ from the model', '',
             "Each strike re-scored with the whip's node mass, joint stiffness, joint damping "
             f'or link length scaled by {", ".join(map(str, beyond.ONE_AT_A_TIME))} one at a '
             'time, and on '
             f'{beyond.JOINT_MODELS} whips with all four scaled at once (uniform in '
             f'1 +- {beyond.JOINT_RANGE}, seed {beyond.JOINT_SEED}). The controller keeps the '
             'nominal model (its gravity compensation does not know the real whip). Cells of '
             'the one-at-a-time columns: hits out of the scalings.', '',
             '| strike | nominal L* (m) | ' + ' | '.join(beyond.PERTURBED) + ' | joint hit rate '
             '| joint L* median / max (m) |', '|---' * (len(beyond.PERTURBED) + 4) + '|']
    joint_rates = {}             # of the strikes that hit the nominal whip
    for key, results in table.items():
        cells = [f'{sum(results[f"{n} x{f}"][1] for f in beyond.ONE_AT_A_TIME)}/'
                 f'{len(beyond.ONE_AT_A_TIME)}' for n in beyond.PERTURBED]
        joint_scores = [results[label] for label, _ in joint]
        rate = beyond.hit_rate(joint_scores)
        if results['nominal'][1]:
            joint_rates[key] = rate
        l_values = [s[0] for s in joint_scores]
        lines.append(f'| {key} | {results["nominal"][0]:.3f} | ' + ' | '.join(cells)
                     + f' | {rate:.0%} | '
                     f'{statistics.median(l_values):.3f} / {max(l_values):.3f} |')
    _plot_robustness(table, single, out_dir / 'robustness.png')
    lines += ['', '![hit or miss per strike and model](robustness.png)', '']
    return lines, table, joint_rates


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


def robust_search_section(study: Study, movements: dict, table: dict, joint_rates: dict):
    """A robust search for the most fragile nominal hits; compared on held-out models.

    `table` holds section 4's scores ({strike: {model label: (L*, hit)}}), the nominal
    movements' rows.
    """
    fragile = sorted((rate, key) for key, rate in joint_rates.items() if rate < 1.0)[:2]
    lines = ['## 5. Robust strikes: searching for the movement that hits the most whips', '',
             f'For the {len(fragile)} most fragile strikes: CMA-ES (seed 1, step '
             f'{beyond.ROBUST_STEP} of the range) from the nominal movement, minimising the '
             f'mean L* over {beyond.ROBUST_MODELS} jointly perturbed training whips (seed '
             f'{beyond.ROBUST_SEED}), {beyond.ROBUST_BUDGET} evaluations of '
             f'{beyond.ROBUST_MODELS} episodes. Both movements are then scored on the '
             f'{beyond.JOINT_MODELS} held-out joint whips of section 4 and the nominal one.', '',
             '| strike | movement | nominal whip | held-out hit rate | L* median / max (m) |',
             '|---|---|---|---|---|']
    if not fragile:
        return lines + ['No strike missed a perturbed whip.', '']
    jobs = []
    for _, key in fragile:
        movement, target = movements[key]
        family = primitive_of(movement)
        jobs.append((target, family.vector(movement), family.name,
                     str(study.log_dir / f'robust-{_slug(key)}.jsonl'),
                     *beyond.robust_search_settings()))
    study.report(f'robust search for {", ".join(k for _, k in fragile)} ...')
    logs = study.pool.starmap_runner(beyond.robust_search_job, jobs)
    joint = beyond.joint_models(beyond.JOINT_MODELS)
    robust_params = []
    for (_, key), (target, _, name, *_), log in zip(fragile, jobs, logs):
        best = beyond.read_run(log)[0]
        robust_params.append(f'{key}: {_fmt(best.best_params)}')
        robust = primitive(name).movement(best.best_params)
        scores = study.pool.starmap_runner(
            beyond.perturbed_job,
            [(robust.to_json(), target, f) for f in [{}] + [f for _, f in joint]])
        nominal = [table[key]['nominal']] + [table[key][label] for label, _ in joint]
        for label, (on_nominal, *held_out) in (('nominal', nominal), ('robust', scores)):
            l_values = [s[0] for s in held_out]
            lines.append(f'| {key} | {label} | {"hit" if on_nominal[1] else "miss"} '
                         f'(L* {on_nominal[0]:.3f}) | {beyond.hit_rate(held_out):.0%} | '
                         f'{statistics.median(l_values):.3f} / {max(l_values):.3f} |')
    lines += ['', 'The robust movements: ' + '; '.join(robust_params) + '.', '']
    return lines


def _slug(text: str) -> str:
    return ''.join(c if c.isalnum() else '-' for c in text).strip('-').lower()


FORMAT_SECTION = [
    '## Movement files', '',
    "A movement file (`whip episode --movement FILE`) is one JSON object: the study's "
    '`initial` (q0i, 4 joint angles in rad, J1..J4), `final` (q0f) and `duration` (D, s) '
    'alone are the 9-parameter movement; two optional fields extend it:', '',
    '- `submovements`: a list of `{"target": [4 angles], "duration": s, "onset": s}`. Each '
    "adds a minimum-jerk step from the previous target (the first's is `final`) to its own, "
    "starting at its onset (from the movement's start): q0(t) = q0i + (q0f - q0i) s(t / D) "
    '+ sum_k (g_k - g_(k-1)) s((t - T_k) / D_k), s the minimum-jerk shape.',
    '- `stiffness_scale`: 2 or more values in [0.25, 4]; Kq(t) = s(t) Kq and Bq(t) = s(t) Bq '
    "(the study's damping ratio kept), s linear between the values, spaced evenly from 0 to "
    'the end of the last submovement, then held. The range keeps Kq positive definite and '
    "within 4x the study's; the plant's instability guard ends any episode that still "
    'diverges.', '',
    "An optional `note` is ignored. A search's log holds the primitive's parameter vector: "
    'the 9 numbers, then per later submovement target(4), duration, onset, then log2 of '
    'each stiffness scale value (`whip reproduce --help` lists the primitives).', '']


def write_report(out_dir, paper_logs='docs/paper/logs', workers: int = 2,
                 report=print) -> Path:
    """Run what is missing, then write OUT/README.md with its figures."""
    out_dir, paper_logs = Path(out_dir), Path(paper_logs)
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    with EpisodePool(workers) as pool:
        study = Study(out_dir, paper_logs, pool, report)
        study.search(study.all_runs)
        lines = ['# Beyond the paper: its open questions on its own model', '',
                 'Made by `whip beyond` from the logs in [logs/](logs/) (and the DIRECT-L logs '
                 'of [docs/paper](../paper/README.md)); delete them to search again. Same model, '
                 'bounds, objective (L*) and stop rule (the first hit) as the paper.', '']
        lines += machine_time(study)
        lines += optimiser_section(study, out_dir)
        section, target6 = target6_section(study, out_dir)
        lines += section
        section, movements = strikes_section(study, new_strikes(study, target6))
        lines += section
        # Table 1's target 6 misses; its L* on perturbed whips is scored all the same.
        movements['T6 Table 1 (a miss)'] = (Movement.from_params(TABLE1[6]), 6)
        section, table, joint_rates = robustness_section(study, movements, out_dir)
        lines += section
        lines += robust_search_section(study, movements, table, joint_rates)
    lines += FORMAT_SECTION
    lines += [f'Regenerated in {time.perf_counter() - start:.0f} s on {workers} workers.', '']
    path = out_dir / 'README.md'
    path.write_text('\n'.join(lines))
    report(f'wrote {path}')
    return path
