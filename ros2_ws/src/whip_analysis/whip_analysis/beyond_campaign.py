"""
`whip beyond`, section 3: campaigns over all six targets beside each optimiser's six searches.

A campaign's rows come from its logs (one per seed); the searches from nothing are section
1's runs, read at the same budget per target.
"""
import math
import statistics

from whip_search.campaign import LOCAL_STEPS, MAX_TARGET_BUDGET, read_campaign

from . import beyond
from .cells import OPTIMISER_LABELS


def campaign_section(study) -> list:
    """Campaigns against each target searched from nothing, at equal budgets, per seed."""
    budget = beyond.BUDGET
    lines = _campaign_intro(budget)
    totals = {}
    campaigns = {seed: read_campaign(study.campaign_log(seed)) for seed in beyond.SEEDS}
    lines += _campaign_rows(campaigns, totals)
    lines += _optimiser_campaign_rows(study, budget, totals)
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
              f'at {MAX_TARGET_BUDGET}.' + _seeds_line(campaigns), '']
    return lines


def _steps_text(steps) -> str:
    """'0.06, then 0.04 and 0.02': the initial steps of local searches tried in turn."""
    first, *rest = steps
    return f'{first}, then {" and ".join(map(str, rest))}' if rest else str(first)


def _campaign_intro(budget: int) -> list:
    return [
        '## 3. Campaigns: all six targets in one run', '',
        '`whip campaign` searches each near target (1-3) from nothing (DIRECT-L) and '
        "each far one from its near partner's strike (BOBYQA, a local trust-region "
        'method; see `whip campaign --help`); the seed picks the order of the near '
        'targets. How its settings were chosen: the local steps '
        f'({_steps_text(LOCAL_STEPS["same direction"])}, from a partner in the same '
        'direction) and the rule that a near target is '
        'never searched from another near one came from pilot runs on these same six '
        "targets (campaign.py's docstring gives their figures; they were not logged), so "
        'this section measures the campaign on the targets it was tuned on; the strike '
        'study below is judged on targets nobody tuned on. Beside it, each target '
        'searched from nothing by each optimiser with '
        f"the same {budget} evaluations per target (section 1's runs). A cell is the "
        f'evaluations that target took (a miss: "> {budget}"); the total counts every '
        'evaluation of the six, and a method hits all six only if no target missed.', '',
        '| method | seed | order | ' + ' | '.join(f'T{t}' for t in beyond.TARGETS)
        + ' | total | all hit |', '|---' * (len(beyond.TARGETS) + 5) + '|',
    ]


def _campaign_rows(campaigns: dict, totals: dict) -> list:
    """Return the campaigns' rows, one per seed; their totals go into totals['campaign']."""
    lines = []
    for seed, result in campaigns.items():
        cells = [str(result.per_target[t].evaluations) if result.per_target[t].hit
                 else f'> {result.per_target[t].evaluations}' for t in beyond.TARGETS]
        totals.setdefault('campaign', []).append((result.evaluations, result.all_hit))
        lines.append(f'| campaign | {seed} | {" ".join(map(str, result.per_target))} | '
                     + ' | '.join(cells) + f' | {result.evaluations} | '
                     f'{"yes" if result.all_hit else "no"} |')
    return lines


def _optimiser_campaign_rows(study, budget: int, totals: dict) -> list:
    """Return each optimiser's six searches from nothing, a row per seed, for comparison."""
    lines = []
    for optimiser in ('direct-l', *beyond.COMPARED):
        seeds = (1,) if optimiser == 'direct-l' else beyond.SEEDS
        per_target = [study.first_hits(t, optimiser, budget) for t in beyond.TARGETS]
        for k, seed in enumerate(seeds):
            hits = [target_hits[k] for target_hits in per_target]
            spent = [h or budget for h in hits]
            all_hit = all(hits)
            totals.setdefault(optimiser, []).append((sum(spent), all_hit))
            cells = [str(h) if h else f'> {budget}' for h in hits]
            shown_seed = '-' if optimiser == 'direct-l' else seed
            lines.append(f'| {OPTIMISER_LABELS[optimiser]} | {shown_seed} | 1-6 | '
                         + ' | '.join(cells) + f' | {"" if all_hit else "> "}{sum(spent)} | '
                         f'{"yes" if all_hit else "no"} |')
    return lines


def _seeds_line(campaigns: dict) -> str:
    """Say whether the seeds gave one result, target by target (computed from the logs)."""
    counts = {tuple((o.evaluations, o.hit) for _, o in sorted(result.per_target.items()))
              for result in campaigns.values()}
    if len(counts) == 1 and len(campaigns) > 1:
        return (f' The {len(campaigns)} seeds give one result target by target (each far '
                "target starts from its partner's strike whatever the order): one "
                f'measurement, not {len(campaigns)}.')
    return f' The {len(campaigns)} seeds give {len(counts)} different results.'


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
