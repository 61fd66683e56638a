"""Table cells the reports share: medians with misses counted, counts, shares."""
import math
import statistics

from whip_search.search import OPTIMISERS

OPTIMISER_LABELS = {name: entry.label for name, entry in OPTIMISERS.items()}


def numbers(values, digits: int = 3) -> str:
    """Return numbers as a table cell: '0.123 -1.000'."""
    return ' '.join(f'{v:.{digits}f}' for v in values)


def first_hit_median(first_hits, budget: int) -> str:
    """
    Return the median over every run of evaluations to the first hit, misses counted.

    `first_hits` has one entry per run (0: no hit within `budget`); a miss counts as more
    than the budget, so a median that falls on a miss reads "> budget".
    """
    if not first_hits:
        return '-'
    median = statistics.median(h if h else math.inf for h in first_hits)
    return f'> {budget}' if math.isinf(median) else f'{median:g}'


def hits_of(first_hits) -> str:
    """'k/n': runs that hit."""
    return f'{sum(1 for h in first_hits if h)}/{len(first_hits)}'


def slug(text: str) -> str:
    """Return a file-name form of a label: 'joint 7' -> 'joint-7'."""
    return ''.join(c if c.isalnum() else '-' for c in text).strip('-').lower()


def share(values, limit: int) -> str:
    """Return the share of cases recovered within `limit` throws, with its count."""
    count = sum(1 for n in values if n and n <= limit)
    return f'{count}/{len(values)} ({count / len(values):.0%})' if values else '-'
