"""
Checks of the messages a node takes, where it takes them: a bad one is dropped, counted.

A node on a shared domain takes whatever any peer publishes on its topics. Each message is
checked before it is used (names, shape, finiteness); one that fails is dropped with its
reason and counted by reason (`Drops`), never raised into the loop that took it. The
counts go out with the episode result and on /diagnostics.
"""
from collections import Counter
import math


class Drops:
    """Messages dropped, counted by kind; `report(line)` hears of each kind's first."""

    def __init__(self, report=None):
        """No drops yet; `report(line)` (e.g. a logger's warning) hears of new kinds."""
        self.counts = Counter()
        self._report = report or (lambda line: None)

    def drop(self, problem) -> None:
        """Count one dropped message of a (kind, detail) problem; the detail is logged once."""
        kind, detail = problem
        if kind not in self.counts:
            self._report(f'dropped a message ({kind}): {detail}')
        self.counts[kind] += 1

    @property
    def total(self) -> int:
        """Return how many messages were dropped."""
        return sum(self.counts.values())

    def clear(self) -> None:
        """Forget the counts (a new episode)."""
        self.counts.clear()

    def summary(self) -> str:
        """Return 'N dropped (reason: n, ...)', or '' if none."""
        if not self.counts:
            return ''
        parts = ', '.join(f'{reason}: {n}' for reason, n in self.counts.most_common())
        return f'{self.total} dropped ({parts})'


def all_finite(values) -> bool:
    """Tell whether every value is a finite number."""
    # A NaN or an infinity makes the sum one: one C loop is the check, every tick. A sum
    # that overflows from finite values is checked value by value.
    return math.isfinite(sum(values)) or all(math.isfinite(v) for v in values)


MAX_ELEMENTS = 1000     # values in a field of a message no robot of this kind sends more of


def size_problem(**fields):
    """Return (kind, detail) if a field holds more than MAX_ELEMENTS values, else None."""
    for name, values in fields.items():
        if len(values) > MAX_ELEMENTS:
            return 'oversized', f"{len(values)} {name}, more than {MAX_ELEMENTS} (a peer's)"
    return None


def joint_state_problem(names, positions, velocities, expected):
    """Return (kind, detail) of why a joint state cannot be used, or None if it can."""
    if names != expected and (len(names) != len(expected) or set(names) != set(expected)):
        return 'joint names', f'{list(names)[:8]} are not {list(expected)}'
    if len(positions) != len(names) or len(velocities) != len(names):
        return 'lengths', (f'{len(positions)} positions and {len(velocities)} velocities for '
                           f'{len(names)} joints')
    if not (all_finite(positions) and all_finite(velocities)):
        return 'not finite', 'a position or velocity is not a finite number'
    return None


def effort_problem(effort, count: int, names=None, expected=None):
    """Return (kind, detail) of why a torque command cannot be used, or None if it can."""
    if names is not None and names != expected and list(names) != list(expected):
        return 'joint names', f'{list(names)[:8]} are not {list(expected)}'
    if len(effort) != count:
        return 'lengths', f'{len(effort)} efforts, not {count}'
    if not all_finite(effort):
        return 'not finite', 'an effort is not a finite number'
    return None
