"""`whip beyond`: the paper's open questions on its own model, as docs/beyond/README.md."""
from pathlib import Path
import statistics

from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_search.evaluation_log import compress_logs
from whip_search.pool import Pool
from whip_search.primitives import primitive
from whip_strike.atlas import default_atlas_path

from . import beyond
from .beyond_adaptation import (
    adaptation_section,
    build_repertoires,
    model_strikes,
    run_adaptations,
)
from .beyond_campaign import campaign_section
from .beyond_robustness import (
    new_strikes,
    robust_search_section,
    robustness_section,
    strikes_section,
)
from .beyond_strike_report import strike_section
from .cells import first_hit_median, hits_of, numbers, OPTIMISER_LABELS
from .file_formats import FORMAT_SECTION, STRIKE_FORMAT_SECTION
from .job_log import logged_results
from .plotting import plt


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
            self.pool.run(beyond.search_job, todo)

    def campaign_log(self, seed: int) -> Path:
        """Return the log of the six-target campaign of a seed."""
        return self.log_dir / f'campaign-s{seed}.jsonl'

    def run_campaigns(self) -> None:
        """Run (or resume, or replay: cheap when complete) the campaigns of every seed."""
        self.report(f'{len(beyond.SEEDS)} campaigns on {self.pool.workers} workers ...')
        self.pool.run(beyond.campaign_job, [
            (seed, beyond.TARGETS, beyond.CAMPAIGN_BUDGET, self.campaign_log(seed))
            for seed in beyond.SEEDS])

    def logged(self, name: str, function, jobs) -> list:
        """Return the results of worker jobs, read from a job log (job_log.py) where there."""
        return logged_results(self.log_dir / f'{name}.jsonl', self.pool.run,
                              function, jobs)

    def records(self, run: beyond.Run) -> list:
        """Return the evaluations a run's log holds, read once (after the searches)."""
        path = self.log(run)
        if path not in self._records:
            self._records[path] = beyond.read_run(path)[1]
        return self._records[path]

    def result(self, run: beyond.Run, budget=None) -> beyond.RunResult:
        return beyond.summarise(self.records(run)[:budget or run.budget])

    def first_hits(self, target: int, optimiser: str, budget: int) -> list:
        """Each seed's first hit within `budget` (0: none), single primitive."""
        return [self.result(r, budget).first_hit for r in self.runs(target, optimiser)]


def machine_time(study: Study):
    """How many episodes the study's searches took and their summed wall time."""
    from whip_search.evaluation_log import logs_in, read_log
    logs = [study.log(run) for run in study.all_runs] + [
        p for p in logs_in(study.log_dir) if p.name.startswith(('campaign-', 'adapt-'))]
    records = [r for path in logs for r in read_log(path)[1]]
    hours = sum(r.get('wall_s', 0.0) for r in records) / 3600
    return [f'The study: {len(logs)} logs (searches, campaigns, adaptations), '
            f'{len(records)} episodes, {hours:.2f} h of episode wall time (summed over the '
            "workers; DIRECT-L's single-primitive runs are the paper reproduction's). The "
            'analyses after them take minutes.', '']


def optimiser_section(study: Study, out_dir: Path):
    early, full = beyond.EARLY_BUDGET, beyond.BUDGET
    lines = ['## 1. Evaluations to the first hit, per optimiser, at equal budgets', '',
             f'Every search stops at its first hit or after {full} evaluations '
             "(DIRECT-L's: the paper reproduction's logs, docs/paper/logs; CMA-ES and CRS2-LM "
             f'seeds {", ".join(map(str, beyond.SEEDS))}), and each is also read at {early}. '
             + _budgets_line(study) +
             'Cells: runs that hit within the budget, and the median over all runs of the '
             f'evaluations to the first hit, a miss counted as more than the budget ("> {early}"'
             f' when the median run misses). DIRECT-L is deterministic: one run.', '',
             f'| target | DIRECT-L at {early} / {full} | CMA-ES hits at {early} / {full} | '
             f'CMA-ES median at {early} / {full} | CRS2-LM hits at {early} / {full} | '
             f'CRS2-LM median at {early} / {full} |', '|---|---|---|---|---|---|']
    plotted = {}
    for t in beyond.TARGETS:
        direct = study.first_hits(t, 'direct-l', full)
        cells = [f'{first_hit_median(study.first_hits(t, "direct-l", early), early)} / '
                 f'{first_hit_median(direct, full)}']
        plotted[(t, 'direct-l')] = [h for h in direct if h]
        for optimiser in beyond.COMPARED:
            at_early = study.first_hits(t, optimiser, early)
            at_full = study.first_hits(t, optimiser, full)
            plotted[(t, optimiser)] = [h for h in at_full if h]
            cells += [f'{hits_of(at_early)} / {hits_of(at_full)}',
                      f'{first_hit_median(at_early, early)} / {first_hit_median(at_full, full)}']
        lines.append(f'| {t} | ' + ' | '.join(cells) + ' |')
    _plot_first_hits(plotted, out_dir / 'first-hits.png')
    lines += ['', '![evaluations to the first hit](first-hits.png)', '']
    return lines


def _budgets_line(study) -> str:
    """Say which logs were made under a smaller budget, and why that changes nothing."""
    from whip_search.evaluation_log import read_log
    runs = [r for r in study.all_runs
            if r.primitive == 'single' and r.optimiser in beyond.COMPARED]
    smaller = [r for r in runs if read_log(study.log(r))[0]['max_evaluations'] < r.budget]
    if not smaller:
        return ''
    hit = all(study.result(r).first_hit for r in smaller)
    outcome = ('all hit within it: a budget only ends a search, so a larger one changes none '
               'of them. ' if hit else 'not all hit within it. ')
    return (f'{len(smaller)} of the {len(runs)} CMA-ES and CRS2-LM logs record a smaller '
            'budget (an earlier plan) and ' + outcome)


def _plot_first_hits(first_hits, path):
    fig, ax = plt.subplots(figsize=(8, 3.8))
    for k, optimiser in enumerate(('direct-l', *beyond.COMPARED)):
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
    rows, hitting = _target6_rows(study)
    lines += rows + ['']
    if not hitting:
        lines += ['No movement hit target 6 within these budgets.', '']
        return lines, None
    return _target6_verdict(study, lines, hitting, out_dir)


def _target6_rows(study: Study) -> tuple:
    """Return the table's rows and [(parameters, first hit, run)] of the runs that hit."""
    lines, hitting = [], []
    for name in ('single', *beyond.RICHER_PRIMITIVES):
        size = primitive(name).size
        for optimiser in ('direct-l', *beyond.COMPARED):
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
    return lines, hitting


def _target6_verdict(study: Study, lines, hitting, out_dir: Path) -> tuple:
    """Store the simplest hitting movement and say so; (lines, (run, movement))."""
    size, first, run = min(hitting, key=lambda h: (h[0], h[1]))
    params = study.result(run).best_params
    movement = primitive(run.primitive).movement(params)
    beyond.write_movement(out_dir / beyond.MOVEMENT_FILE, movement,
                          f'target 6, {run.primitive} primitive, found by '
                          f'{OPTIMISER_LABELS[run.optimiser]} (seed {run.seed}) at evaluation '
                          f'{first}; score it with whip episode --target 6 --movement FILE')
    verdict = ('**a single primitive is sufficient for target 6**' if run.primitive == 'single'
               else 'target 6 needs more than the single primitive within these budgets')
    lines += [f'Verdict: {verdict}. The simplest hit ({size} parameters) is {run.primitive}, '
              f'found by {OPTIMISER_LABELS[run.optimiser]} seed {run.seed} at evaluation '
              f'{first}, stored in [{beyond.MOVEMENT_FILE}]({beyond.MOVEMENT_FILE}):', '',
              f'    {numbers(movement.numbers)}', '',
              '```sh',
              f'whip episode --target 6 --movement docs/beyond/{beyond.MOVEMENT_FILE} --json',
              '```', '']
    return lines, (run, movement)


def write_report(out_dir, paper_logs='docs/paper/logs', workers: int = 2,
                 report=print, address: str = None, atlas=None,
                 report_only: bool = False) -> Path:
    """
    Run what is missing, then write OUT/README.md with its figures.

    Jobs are Ray tasks: a local Ray of `workers` CPUs, or the cluster at `address`;
    `atlas` is the strike study's (default: the installed one). With `report_only` the
    report is written from the logs in this process, and the strike cases not finished
    are counted apart, not run.
    """
    out_dir, paper_logs = Path(out_dir), Path(paper_logs)
    out_dir.mkdir(parents=True, exist_ok=True)
    atlas = atlas or default_atlas_path()
    if report_only:
        workers, address = 1, None
    with Pool(workers, address) as pool:
        study = Study(out_dir, paper_logs, pool, report)
        study.search(study.all_runs)
        study.run_campaigns()
        lines = ['# Beyond the paper: its open questions on its own model', '',
                 'Made by `whip beyond` from the logs in [logs/](logs/) (and the DIRECT-L logs '
                 'of [docs/paper](../paper/README.md)); delete them to search again. Same model, '
                 'bounds, objective (L*) and stop rule (the first hit) as the paper.', '']
        sections = _sections(study, out_dir)
        lines += machine_time(study) + sections      # counted once every run is done
        report('strike study ...')
        lines += strike_section(out_dir / 'logs', atlas, pool.run, report_only)
    lines += FORMAT_SECTION + STRIKE_FORMAT_SECTION
    path = out_dir / 'README.md'
    path.write_text('\n'.join(lines))
    if not report_only:                         # every search and strike case is finished
        compress_logs(out_dir / 'logs')
    report(f'wrote {path}')
    return path


def _sections(study: Study, out_dir: Path) -> list:
    """Return sections 1-7, running what their logs lack."""
    lines = optimiser_section(study, out_dir)
    section, target6 = target6_section(study, out_dir)
    lines += section + campaign_section(study)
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
    return lines + robust_search_section(study, movements, table, joint_rates)
