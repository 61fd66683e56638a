"""`whip beyond`: the paper's open questions on its own model, as docs/beyond/README.md."""
from dataclasses import replace
import math
from pathlib import Path
import statistics
import time

import numpy as np
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_optimizer.atlas import default_atlas_path
from whip_optimizer.episode import EpisodeRunner
from whip_optimizer.primitives import LOWER_BOUNDS, primitive, primitive_of, UPPER_BOUNDS
from whip_optimizer.search import STOCHASTIC
from whip_optimizer.tasks import task_map, TaskPool

from . import beyond
from .analysis import fit_plane, miss_deviation
from .beyond_adaptation import adaptation_section, build_repertoires, run_adaptations
from .beyond_strike import STRIKE_FORMAT_SECTION, strike_section
from .cells import first_hit_median, hits_of, slug
from .paper import hand_path, SENSITIVITY_RESOLUTION, SENSITIVITY_STEP, trace_episode
from .plotting import plt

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
        """Return the study's runs of one target, optimiser and primitive (one per seed)."""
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

    def campaign_log(self, seed: int) -> Path:
        """Return the log of the six-target campaign of a seed."""
        return self.log_dir / f'campaign-s{seed}.jsonl'

    def run_campaigns(self) -> None:
        """Run (or resume, or replay: cheap when complete) the campaigns of every seed."""
        self.report(f'{len(beyond.SEEDS)} campaigns on {self.pool.workers} workers ...')
        self.pool.starmap_runner(beyond.campaign_job, [
            (seed, beyond.TARGETS, beyond.CAMPAIGN_BUDGET, self.campaign_log(seed))
            for seed in beyond.SEEDS])

    def records(self, run: beyond.Run) -> list:
        """Return the evaluations a run's log holds, read once (after the searches)."""
        path = self.log(run)
        if path not in self._records:
            self._records[path] = beyond.read_run(path)[1]
        return self._records[path]

    def result(self, run: beyond.Run, budget=None) -> beyond.RunResult:
        return beyond.summarise(self.records(run)[:budget or run.budget])


def machine_time(study: Study):
    """How many episodes the study's searches took and their summed wall time."""
    from whip_optimizer.evaluation_log import read_log
    logs = [study.log(run) for run in study.all_runs] + sorted(
        p for p in study.log_dir.glob('*.jsonl') if p.name.startswith(('campaign-', 'adapt-')))
    records = [r for path in logs for r in read_log(path)[1]]
    hours = sum(r.get('wall_s', 0.0) for r in records) / 3600
    return [f'The study: {len(logs)} logs (searches, campaigns, adaptations), '
            f'{len(records)} episodes, {hours:.2f} h of episode wall time (summed over the '
            "workers; DIRECT-L's single-primitive runs are the paper reproduction's). The "
            'analyses after them take minutes.', '']


def first_hits(study: Study, target: int, optimiser: str, budget: int) -> list:
    """Each seed's first hit within `budget` (0: none), single primitive."""
    return [study.result(r, budget).first_hit for r in study.runs(target, optimiser)]


def optimiser_section(study: Study, out_dir: Path):
    early, full = beyond.EARLY_BUDGET, beyond.BUDGET
    lines = ['## 1. Evaluations to the first hit, per optimiser, at equal budgets', '',
             f"Every search had {full} evaluations (DIRECT-L's: the paper reproduction's "
             'logs, docs/paper/logs; CMA-ES and CRS2-LM seeds '
             f'{", ".join(map(str, beyond.SEEDS))}), and each is also read at {early}. '
             'Cells: runs that hit within the budget, and the median over all runs of the '
             f'evaluations to the first hit, a miss counted as more than the budget ("> {early}"'
             f' when the median run misses). DIRECT-L is deterministic: one run.', '',
             f'| target | DIRECT-L at {early} / {full} | CMA-ES hits at {early} / {full} | '
             f'CMA-ES median at {early} / {full} | CRS2-LM hits at {early} / {full} | '
             f'CRS2-LM median at {early} / {full} |', '|---|---|---|---|---|---|']
    plotted = {}
    for t in beyond.TARGETS:
        direct = first_hits(study, t, 'direct-l', full)
        cells = [f'{first_hit_median(first_hits(study, t, "direct-l", early), early)} / '
                 f'{first_hit_median(direct, full)}']
        plotted[(t, 'direct-l')] = [h for h in direct if h]
        for optimiser in STOCHASTIC:
            at_early = first_hits(study, t, optimiser, early)
            at_full = first_hits(study, t, optimiser, full)
            plotted[(t, optimiser)] = [h for h in at_full if h]
            cells += [f'{hits_of(at_early)} / {hits_of(at_full)}',
                      f'{first_hit_median(at_early, early)} / {first_hit_median(at_full, full)}']
        lines.append(f'| {t} | ' + ' | '.join(cells) + ' |')
    _plot_first_hits(plotted, out_dir / 'first-hits.png')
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
    ax.axhline(beyond.BUDGET, color='0.6', ls=':', label=f'budget ({beyond.BUDGET})')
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
             'targets"; DIRECT-L ended target 6 at L* = 0.102 m after 600 evaluations. Every '
             f'primitive is searched with the same budget ({beyond.BUDGET}) by DIRECT-L and by '
             f'CMA-ES over the same seeds ({", ".join(map(str, beyond.PRIMITIVE_SEEDS))}); '
             'the median of first hits counts a miss as more than the budget.', '',
             '| primitive (parameters) | optimiser | budget | hits | median first hit '
             f'| best L* (m) | best L* at {beyond.EARLY_BUDGET} (m) |',
             '|---|---|---|---|---|---|---|']
    hitting = []          # (parameters, first hit, run)
    for name in ('single', *beyond.RICHER_PRIMITIVES):
        size = primitive(name).size
        for optimiser in ('direct-l', *STOCHASTIC):
            runs = study.runs(6, optimiser, name)
            if not runs:
                continue            # CRS2-LM on richer primitives: see primitive_runs
            results = [study.result(r) for r in runs]
            hits = [r.first_hit for r in results]
            hitting += [(size, r.first_hit, run) for r, run in zip(results, runs) if r.first_hit]
            early = [study.result(r, beyond.EARLY_BUDGET).best_l_star for r in runs]
            lines.append(f'| {name} ({size}) | {OPTIMISER_LABELS[optimiser]} | '
                         f'{runs[0].budget} | {hits_of(hits)} | '
                         f'{first_hit_median(hits, runs[0].budget)} | '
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
    lines = ["## 4. The new strikes beside Table 1's: planarity and duration sensitivity", '',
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
             '| joint L* median / max (m) |', '|---' * (len(beyond.PERTURBED) + 5) + '|']
    joint_rates = {}             # of the strikes that hit the nominal whip
    for key, results in table.items():
        target = movements[key][1]
        cells = [f'{sum(results[f"{n} x{f}"][1] for f in beyond.ONE_AT_A_TIME)}/'
                 f'{len(beyond.ONE_AT_A_TIME)}' for n in beyond.PERTURBED]
        reach = [results[label] for label, f in joint if beyond.reachable(target, f)]
        if results['nominal'][1]:
            joint_rates[key] = beyond.hit_rate(reach)
        l_values = [results[label][0] for label, _ in joint]
        lines.append(f'| {key} | {results["nominal"][0]:.3f} | ' + ' | '.join(cells)
                     + f' | {_rate(reach)} | {len(joint) - len(reach)} | '
                     f'{statistics.median(l_values):.3f} / {max(l_values):.3f} |')
    _plot_robustness(table, single, out_dir / 'robustness.png')
    lines += ['', '![hit or miss per strike and model](robustness.png)', '']
    lines += reach_lines(joint)
    return lines, table, joint_rates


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


def robust_search_section(study: Study, movements: dict, table: dict, joint_rates: dict):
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
             '(95% interval) | L* median / max (m) |', '|---|---|---|---|---|']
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
        reach = [beyond.reachable(target, f) for _, f in joint]
        for label, (on_nominal, *held_out) in (('nominal', nominal), ('robust', scores)):
            l_values = [s[0] for s in held_out]
            reachable = [s for s, ok in zip(held_out, reach) if ok]
            lines.append(f'| {key} | {label} | {"hit" if on_nominal[1] else "miss"} '
                         f'(L* {on_nominal[0]:.3f}) | {_rate(reachable)} | '
                         f'{statistics.median(l_values):.3f} / {max(l_values):.3f} |')
    lines += ['', 'The robust movements: ' + '; '.join(robust_params) + '.', '']
    return lines


def campaign_section(study: Study) -> list:
    """Campaigns against each target searched from nothing, at equal budgets, per seed."""
    from whip_optimizer.campaign import MAX_TARGET_BUDGET, read_campaign
    budget = beyond.BUDGET
    lines = ['## 3. Campaigns: all six targets in one run', '',
             '`whip campaign` searches one target from nothing (DIRECT-L) and each next from '
             'the strike of the nearest target found so far (BOBYQA, a local trust-region '
             'method; see `whip campaign --help`); the seed picks the order of the near '
             'targets. Beside it, each target searched from nothing by each optimiser with '
             f"the same {budget} evaluations per target (section 1's runs). A cell is the "
             f'evaluations that target took (a miss: "> {budget}"); the total counts every '
             'evaluation of the six, and a method hits all six only if no target missed.', '',
             '| method | seed | order | ' + ' | '.join(f'T{t}' for t in beyond.TARGETS)
             + ' | total | all hit |', '|---' * (len(beyond.TARGETS) + 5) + '|']
    totals = {}
    for seed in beyond.SEEDS:
        result = read_campaign(study.campaign_log(seed))
        cells = [str(result.per_target[t].evaluations) if result.per_target[t].hit
                 else f'> {result.per_target[t].evaluations}' for t in beyond.TARGETS]
        totals.setdefault('campaign', []).append((result.evaluations, result.all_hit))
        lines.append(f'| campaign | {seed} | {" ".join(map(str, result.per_target))} | '
                     + ' | '.join(cells) + f' | {result.evaluations} | '
                     f'{"yes" if result.all_hit else "no"} |')
    for optimiser in ('direct-l', *STOCHASTIC):
        seeds = (1,) if optimiser == 'direct-l' else beyond.SEEDS
        for k, seed in enumerate(seeds):
            hits = [first_hits(study, t, optimiser, budget)[k] for t in beyond.TARGETS]
            spent = [h or budget for h in hits]
            all_hit = all(hits)
            totals.setdefault(optimiser, []).append((sum(spent), all_hit))
            cells = [str(h) if h else f'> {budget}' for h in hits]
            shown_seed = '-' if optimiser == 'direct-l' else seed
            lines.append(f'| {OPTIMISER_LABELS[optimiser]} | {shown_seed} | 1-6 | '
                         + ' | '.join(cells) + f' | {"" if all_hit else "> "}{sum(spent)} | '
                         f'{"yes" if all_hit else "no"} |')
    lines += ['', '| method | runs hitting all six | median total evaluations |',
              '|---|---|---|']
    for method, runs in totals.items():
        hit_all = sum(1 for _, ok in runs if ok)
        median = statistics.median(total if ok else math.inf for total, ok in runs)
        text = f'{median:.0f}' if math.isfinite(median) else \
            f'> {max(total for total, _ in runs)} (the median run misses a target)'
        lines.append(f'| {OPTIMISER_LABELS.get(method, method)} | {hit_all}/{len(runs)} | '
                     f'{text} |')
    lines += ['', campaign_verdict(totals['campaign']) + f' The campaign caps each target '
              f'at {MAX_TARGET_BUDGET}.', '']
    return lines


def campaign_verdict(runs) -> str:
    """Return the campaign against its aims, from its rows: [(total evaluations, all hit)]."""
    median = statistics.median(total if ok else math.inf for total, ok in runs)
    every = all(ok for _, ok in runs)
    shown = f'{median:.0f}' if math.isfinite(median) else 'beyond the budget (a median ' \
        'run misses a target)'
    return (f'Against the aims (all six hit in every seed; a median total of at most 600, 300 '
            f'the mark): all six were hit in {sum(ok for _, ok in runs)}/{len(runs)} seeds '
            f'({"met" if every else "not met"}); the median total is {shown} '
            f'({"met" if median <= 600 else "not met"}; the mark '
            f'{"met" if median <= 300 else "not met"}).')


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


def model_strikes(target6) -> dict:
    """
    {target: (name, Movement)}: the model's strikes adaptation starts from.

    Table 1's for targets 1-5 and the stored target-6 hit (Table 1's target 6 misses).
    """
    strikes = {t: ('Table 1', Movement.from_params(TABLE1[t])) for t in beyond.TARGETS
               if t != 6}
    if target6 is not None:
        strikes[6] = (MOVEMENT_FILE, target6[1])
    return strikes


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
    'each stiffness scale value (`whip reproduce --help` lists the primitives).', '',
    '## Whip files', '',
    'A whip file (`whip episode|reproduce|adapt --whip FILE`, `whip up --whip FILE`) is one '
    'JSON object with any of `node_mass` (kg, per node), `link_length` (m, per link), '
    '`stiffness` and `damping` (N m/rad and N m s/rad, of each hinge after the first), '
    "absolute positive values; the fields it leaves out are the study's (0.012 kg, "
    '0.072 m, 0.242, 0.092). The plant node takes the same values as its parameters '
    '`whip_node_mass`, `whip_link_length`, `whip_stiffness`, `whip_damping` (applied at '
    "configure). Only the plant sees it: the controller's gravity compensation and the "
    "optimiser keep the study's model, as on a robot. An optional `note` is ignored.", '',
    '```json', '{"link_length": 0.0756, "node_mass": 0.0108, "note": "5% longer, 10% lighter"}',
    '```', '',
    '## Repertoire files', '',
    'A repertoire file (`whip adapt --repertoire FILE`; `whip beyond` writes '
    '`repertoire-tN.json` per target) is one JSON object: `repertoire` (format 1), `target`, '
    '`primitive`, `strike` (the parameter vector of the model strike it was built from: '
    '`whip adapt` refuses another), `whips` (the simulated whips the strike misses: `label`, '
    '`factors` of the study whip fields node_mass, link_length, stiffness, damping, and '
    '`strike_l_star`, the strike L* on that whip), `candidates` (the strikes adapted to '
    'them: `whip`, `params`) and `l_star` (per whip, per candidate: the L* the candidate '
    'scores on that whip, 0 for a hit).', '']


def write_report(out_dir, paper_logs='docs/paper/logs', workers: int = 2,
                 report=print, address: str = None, atlas=None) -> Path:
    """
    Run what is missing, then write OUT/README.md with its figures.

    Jobs are Ray tasks: a local Ray of `workers` CPUs, or the cluster at `address`;
    `atlas` is the strike study's (default: the installed one).
    """
    out_dir, paper_logs = Path(out_dir), Path(paper_logs)
    out_dir.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    atlas = atlas or default_atlas_path()
    with task_map(workers, address) as run:
        study = Study(out_dir, paper_logs, TaskPool(run, workers), report)
        study.search(study.all_runs)
        study.run_campaigns()
        lines = ['# Beyond the paper: its open questions on its own model', '',
                 'Made by `whip beyond` from the logs in [logs/](logs/) (and the DIRECT-L logs '
                 'of [docs/paper](../paper/README.md)); delete them to search again. Same model, '
                 'bounds, objective (L*) and stop rule (the first hit) as the paper.', '']
        head = len(lines)              # the machine time goes here, once every run is done
        lines += optimiser_section(study, out_dir)
        section, target6 = target6_section(study, out_dir)
        lines += section
        lines += campaign_section(study)
        section, movements = strikes_section(study, new_strikes(study, target6))
        lines += section
        # Table 1's target 6 misses; its L* on perturbed whips is scored all the same.
        movements['T6 Table 1 (a miss)'] = (Movement.from_params(TABLE1[6]), 6)
        section, table, joint_rates = robustness_section(study, movements, out_dir)
        lines += section
        strikes = model_strikes(target6)
        run_adaptations(study, strikes)
        repertoires = build_repertoires(study, strikes)
        run_adaptations(study, strikes, repertoires)
        lines += adaptation_section(study, strikes, repertoires)
        lines += robust_search_section(study, movements, table, joint_rates)
        report('strike study ...')
        lines += strike_section(out_dir / 'logs', atlas, run)
        lines[head:head] = machine_time(study)
    lines += FORMAT_SECTION + STRIKE_FORMAT_SECTION
    lines += [f'Regenerated in {time.perf_counter() - start:.0f} s on {workers} workers.', '']
    path = out_dir / 'README.md'
    path.write_text('\n'.join(lines))
    report(f'wrote {path}')
    return path
