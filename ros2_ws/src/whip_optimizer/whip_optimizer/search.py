"""DIRECT-L over the 9 movement parameters, with the study's settings, through NLopt."""
import math
import time
from dataclasses import dataclass

import nlopt

PI = math.pi
LOWER_BOUNDS = (-0.5 * PI, -0.5 * PI, -0.5 * PI, 0.0, 0.1 * PI, -0.5 * PI, -0.5 * PI, 0.0, 0.4)
UPPER_BOUNDS = (-0.1 * PI, 0.5 * PI, 0.5 * PI, 0.9 * PI, PI, 0.5 * PI, 0.5 * PI, 0.9 * PI, 1.5)
MAX_EVALUATIONS = 600
MAX_BUDGET = 100_000     # the largest evaluation budget a search accepts
STOP_VALUE = 1e-5        # any hit (L* = 0) stops the search


def start_point():
    return [(lo + hi) / 2 for lo, hi in zip(LOWER_BOUNDS, UPPER_BOUNDS)]


@dataclass(frozen=True)
class Evaluation:
    number: int
    params: list
    l_star: float
    hit: bool
    wall_s: float


@dataclass(frozen=True)
class SearchResult:
    """The best evaluation of a search, how many there were, and whether it was stopped."""

    evaluations: int
    params: list
    l_star: float
    hit: bool
    wall_s: float
    stopped: bool = False      # ended by `should_stop` before the budget or a hit
    replayed: int = 0          # evaluations taken from a resumed log, not simulated


class SearchStopped(Exception):
    """Raised by `should_stop` users: the search was asked to stop (a cancelled goal)."""


def direct_l(evaluate, max_evaluations: int = MAX_EVALUATIONS, stop_value: float = STOP_VALUE,
             on_evaluation=None, should_stop=None) -> SearchResult:
    """Minimise `evaluate(params) -> (l_star, hit)` by DIRECT-L from the bounds' midpoint.

    `on_evaluation(Evaluation)` is called after each evaluation (progress, logging);
    `should_stop()`, checked before each evaluation, ends the search early with the best
    so far. An exception raised by `evaluate` or `on_evaluation` ends the search and is
    raised again as it was (NLopt's callback would otherwise replace it by a SystemError).
    """
    if max_evaluations < 1:
        raise ValueError('the evaluation budget must be at least 1')
    start = time.perf_counter()
    history = []
    failure = []
    requested = []                 # a stop asked by should_stop (not the budget's own)
    opt = nlopt.opt(nlopt.GN_DIRECT_L, len(LOWER_BOUNDS))

    def objective(x, grad):
        # Stopping goes through opt.force_stop() and a normal return, never an exception
        # through NLopt's callback: that would lose the reason (a SystemError) and NLopt
        # may call again before it sees the stop, so every later call returns at once.
        if failure or opt.get_force_stop():
            return math.inf
        if len(history) >= max_evaluations:     # NLopt's DIRECT may ask one more (budget 1)
            opt.force_stop()
            return math.inf
        if should_stop is not None and should_stop():
            requested.append(True)
            opt.force_stop()
            return math.inf
        t0 = time.perf_counter()
        params = [float(v) for v in x]
        try:
            value, hit = evaluate(params)
            record = Evaluation(len(history) + 1, params, float(value), bool(hit),
                                time.perf_counter() - t0)
            history.append(record)
            if on_evaluation:
                on_evaluation(record)
        except Exception as error:       # raised again after optimize()
            failure.append(error)
            opt.force_stop()
            return math.inf
        return record.l_star

    opt.set_lower_bounds(list(LOWER_BOUNDS))
    opt.set_upper_bounds(list(UPPER_BOUNDS))
    opt.set_maxeval(max_evaluations)
    opt.set_stopval(stop_value)
    opt.set_min_objective(objective)
    stopped = False
    try:
        opt.optimize(start_point())
    except nlopt.RoundoffLimited:
        pass   # DIRECT-L may end this way; the best point so far stands
    except nlopt.ForcedStop:
        stopped = bool(requested)
    if failure:
        raise failure[0]
    return best_of(history, time.perf_counter() - start, stopped)


def best_of(history, wall_s: float, stopped: bool = False) -> SearchResult:
    """The SearchResult of a list of Evaluations (no evaluation: L* infinite, no params)."""
    if not history:
        return SearchResult(0, [], math.inf, False, wall_s, stopped)
    best = min(history, key=lambda e: e.l_star)
    return SearchResult(evaluations=len(history), params=best.params, l_star=best.l_star,
                        hit=best.hit, wall_s=wall_s, stopped=stopped)
