"""DIRECT-L over the 9 movement parameters, with the study's settings, through NLopt."""
import json
import math
import time
from dataclasses import dataclass

import nlopt

PI = math.pi
LOWER_BOUNDS = (-0.5 * PI, -0.5 * PI, -0.5 * PI, 0.0, 0.1 * PI, -0.5 * PI, -0.5 * PI, 0.0, 0.4)
UPPER_BOUNDS = (-0.1 * PI, 0.5 * PI, 0.5 * PI, 0.9 * PI, PI, 0.5 * PI, 0.5 * PI, 0.9 * PI, 1.5)
MAX_EVALUATIONS = 600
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
    evaluations: int
    params: list
    l_star: float
    hit: bool
    wall_s: float


class EvaluationLog:
    """Append-only JSON lines, one per evaluation; flushed at once so a crash loses none."""

    def __init__(self, path):
        self._file = open(path, 'a', encoding='utf-8')

    def write(self, record: dict) -> None:
        self._file.write(json.dumps(record) + '\n')
        self._file.flush()

    def close(self) -> None:
        self._file.close()


def direct_l(evaluate, max_evaluations: int = MAX_EVALUATIONS, stop_value: float = STOP_VALUE,
             on_evaluation=None) -> SearchResult:
    """Minimise `evaluate(params) -> (l_star, hit)` by DIRECT-L from the bounds' midpoint.

    `on_evaluation(Evaluation)` is called after each evaluation (progress, logging).
    """
    if max_evaluations < 1:
        raise ValueError('the evaluation budget must be at least 1')
    start = time.perf_counter()
    history = []

    def objective(x, grad):
        t0 = time.perf_counter()
        params = [float(v) for v in x]
        value, hit = evaluate(params)
        record = Evaluation(len(history) + 1, params, float(value), bool(hit),
                            time.perf_counter() - t0)
        history.append(record)
        if on_evaluation:
            on_evaluation(record)
        return record.l_star

    opt = nlopt.opt(nlopt.GN_DIRECT_L, len(LOWER_BOUNDS))
    opt.set_lower_bounds(list(LOWER_BOUNDS))
    opt.set_upper_bounds(list(UPPER_BOUNDS))
    opt.set_maxeval(max_evaluations)
    opt.set_stopval(stop_value)
    opt.set_min_objective(objective)
    try:
        opt.optimize(start_point())
    except nlopt.RoundoffLimited:
        pass   # DIRECT-L may end this way; the best point so far stands
    best = min(history, key=lambda e: e.l_star)
    return SearchResult(evaluations=len(history), params=best.params, l_star=best.l_star,
                        hit=best.hit, wall_s=time.perf_counter() - start)
