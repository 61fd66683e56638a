"""
The searches over movement parameters, each declared once in OPTIMISERS.

- `direct-l`: NLopt's GN_DIRECT_L from the bounds' midpoint, the study's settings;
  deterministic (no seed).
- `cma-es`: pycma's CMA-ES in the box scaled to [0, 1], from the midpoint with step 0.25,
  the default population (4 + 3 ln n), restarted with a doubled population (IPOP) when it
  converges before the budget; each generation can be evaluated in parallel.
- `crs2-lm`: NLopt's controlled random search with local mutation (Kaelo and Ali 2006), a
  global population method from the same library as DIRECT-L; it proposes one point at a
  time, each from the last, so it runs serially (its seeds run in parallel instead).
- `bobyqa`: NLopt's BOBYQA (Powell 2009), a local method that fits a quadratic model of L*
  in a trust region: from a known movement (`start`, initial step `step` of each range),
  a few tens of evaluations reach a hit nearby (the campaigns and adaptation use it).
Every search stops at the first hit (L* = 0) or at its budget, and `should_stop` (checked
before each evaluation, or before each generation when it is evaluated in parallel) ends it
early with the best so far. The evaluations and their order depend only on the objective
and the seed, so a parallel generation gives exactly the serial run's results.

Adding an optimiser is one Optimiser entry in OPTIMISERS and its run function: the CLI's
choices and help, the logs' settings, the reports' labels and the goals' checks read the
table (whip_msgs' Optimise comments are checked against it).
"""
from dataclasses import dataclass, field
import math
import time
from typing import Callable

import nlopt
from whip_common.output import shown

from .primitives import LOWER_BOUNDS, UPPER_BOUNDS

MAX_EVALUATIONS = 600
MAX_BUDGET = 100_000     # the largest evaluation budget a search accepts
STOP_VALUE = 1e-5        # any hit (L* = 0) stops the search
DEFAULT_OPTIMISER = 'direct-l'
CMA_STEP = 0.25          # initial step of CMA-ES in the box scaled to [0, 1]
LOCAL_STEP = 0.02        # initial step of BOBYQA, a share of each parameter's range
CMA_RESTART_SEED = 7919  # restart r of CMA-ES is seeded with seed + r * 7919
UNSCORED = 10.0          # what a population method is told for a non-finite L* (m)


def start_point(lower=LOWER_BOUNDS, upper=UPPER_BOUNDS):
    return [(lo + hi) / 2 for lo, hi in zip(lower, upper)]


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


class _Ledger:
    """The evaluations of a search so far, and whether it must end (hit, budget, stop)."""

    def __init__(self, max_evaluations, stop_value, on_evaluation, should_stop):
        if max_evaluations < 1:
            raise ValueError('the evaluation budget must be at least 1')
        self.budget, self.stop_value = max_evaluations, stop_value
        self.on_evaluation, self.should_stop = on_evaluation, should_stop
        self.history, self.stop_requested = [], False
        self.start = time.perf_counter()

    @property
    def finished(self) -> bool:
        """Return a hit, the whole budget, or a requested stop."""
        return (self.stop_requested or len(self.history) >= self.budget
                or (bool(self.history) and self.history[-1].l_star <= self.stop_value))

    def asked_to_stop(self) -> bool:
        if self.should_stop is not None and self.should_stop():
            self.stop_requested = True
        return self.stop_requested

    def record(self, params, value, hit, wall_s) -> Evaluation:
        evaluation = Evaluation(len(self.history) + 1, [float(v) for v in params],
                                float(value), bool(hit), wall_s)
        self.history.append(evaluation)
        if self.on_evaluation:
            self.on_evaluation(evaluation)
        return evaluation

    def result(self) -> SearchResult:
        return best_of(self.history, time.perf_counter() - self.start, self.stop_requested)


def optimise(evaluate, optimiser: str = DEFAULT_OPTIMISER, seed: int = 1,
             lower=LOWER_BOUNDS, upper=UPPER_BOUNDS, max_evaluations: int = MAX_EVALUATIONS,
             stop_value: float = STOP_VALUE, on_evaluation=None, should_stop=None,
             evaluate_batch=None, start=None, step: float = None) -> SearchResult:
    """
    Minimise `evaluate(params) -> (l_star, hit)` over the box with `optimiser`.

    `on_evaluation(Evaluation)` is called after each evaluation (progress, logging);
    `should_stop()` ends the search early with the best so far. `evaluate_batch(list of
    params) -> list of (l_star, hit)`, if given, evaluates a CMA-ES generation at once (a
    worker pool). `start` (a parameter vector) and `step` (in the box scaled to [0, 1])
    replace CMA-ES's or BOBYQA's midpoint and initial step, for a local search about a
    known movement (BOBYQA's default step is LOCAL_STEP). An exception raised by an
    evaluation or by `on_evaluation` ends the search and is raised again as it was.
    """
    entry = optimiser_named(optimiser)
    ledger = _Ledger(max_evaluations, stop_value, on_evaluation, should_stop)
    entry.run(Problem(evaluate, evaluate_batch, list(lower), list(upper), seed, start, step),
              ledger)
    return ledger.result()


def direct_l(evaluate, max_evaluations: int = MAX_EVALUATIONS, stop_value: float = STOP_VALUE,
             on_evaluation=None, should_stop=None) -> SearchResult:
    """Return the study's search: DIRECT-L over the study's bounds from their midpoint."""
    return optimise(evaluate, 'direct-l', max_evaluations=max_evaluations,
                    stop_value=stop_value, on_evaluation=on_evaluation,
                    should_stop=should_stop)


@dataclass(frozen=True)
class Problem:
    """What an optimiser's run is given: the objective, the box, the seed, a start."""

    evaluate: Callable           # params -> (l_star, hit)
    evaluate_batch: Callable     # [params] -> [(l_star, hit)], or None
    lower: list
    upper: list
    seed: int
    start: list = None           # a known movement to search about (local methods)
    step: float = None           # the initial step about it, in the box scaled to [0, 1]


def _direct_l(problem: Problem, ledger) -> None:
    _nlopt(nlopt.GN_DIRECT_L, problem.evaluate, problem.lower, problem.upper, ledger)


def _crs2_lm(problem: Problem, ledger) -> None:
    nlopt.srand(problem.seed)
    _nlopt(nlopt.GN_CRS2_LM, problem.evaluate, problem.lower, problem.upper, ledger)


def _bobyqa(problem: Problem, ledger) -> None:
    _nlopt(nlopt.LN_BOBYQA, problem.evaluate, problem.lower, problem.upper, ledger,
           problem.start, problem.step or LOCAL_STEP)


def _cma(problem: Problem, ledger) -> None:
    _cma_es(problem.evaluate, problem.evaluate_batch, problem.lower, problem.upper,
            problem.seed, ledger, problem.start, problem.step or CMA_STEP)


def _cma_version() -> dict:
    import cma
    return {'cma': cma.__version__.split()[0]}


@dataclass(frozen=True)
class Optimiser:
    """One optimiser, declared once: what the CLI, logs, reports and goals know of it."""

    name: str              # as --optimiser and a goal's `optimiser` take it
    label: str             # as the reports print it
    library: str           # as a log's settings record it: the library's own name
    summary: str           # one clause of --optimiser's help
    run: Callable          # run(Problem, ledger): evaluates through ledger.record
    stochastic: bool = False        # takes a seed (a log records it)
    batched: bool = False           # evaluates a generation at once: a pool helps
    versions: Callable = field(default=dict)    # -> the library versions a log records


OPTIMISERS = {entry.name: entry for entry in (
    Optimiser('direct-l', 'DIRECT-L', 'NLopt GN_DIRECT_L', "the study's NLopt DIRECT-L "
              '(deterministic)', _direct_l),
    Optimiser('cma-es', 'CMA-ES', 'pycma CMA-ES', 'pycma CMA-ES, its generations over a '
              'pool of episodes', _cma, stochastic=True, batched=True, versions=_cma_version),
    Optimiser('crs2-lm', 'CRS2-LM', 'NLopt GN_CRS2_LM', 'NLopt controlled random search',
              _crs2_lm, stochastic=True),
    Optimiser('bobyqa', 'BOBYQA', 'NLopt LN_BOBYQA', 'NLopt BOBYQA, a local search from the '
              "bounds' midpoint", _bobyqa),
)}


def optimiser_named(name: str) -> Optimiser:
    """Return the table's entry of `name`; ValueError naming the choices."""
    if name not in OPTIMISERS:
        raise ValueError(f'unknown optimiser {shown(name)}: use one of {", ".join(OPTIMISERS)}')
    return OPTIMISERS[name]


def _nlopt(algorithm, evaluate, lower, upper, ledger, start=None, step=None) -> None:
    """
    Return an NLopt search; from `start` with initial `step` (a share of each range) if given.

    A local method (a `step`) is told UNSCORED for an L* that is not finite: its model
    needs a number. DIRECT-L and CRS2-LM see L* as it is (Table 1 depends on it).
    """
    failure = []
    opt = nlopt.opt(algorithm, len(lower))

    def objective(x, grad):
        # Stopping goes through opt.force_stop() and a normal return, never an exception
        # through NLopt's callback: that would lose the reason (a SystemError) and NLopt
        # may call again before it sees the stop, so every later call returns at once.
        if failure or opt.get_force_stop():
            return math.inf
        if ledger.finished or ledger.asked_to_stop():   # DIRECT may ask one more (budget 1)
            opt.force_stop()
            return math.inf
        t0 = time.perf_counter()
        try:
            value, hit = evaluate([float(v) for v in x])
            value = ledger.record(x, value, hit, time.perf_counter() - t0).l_star
            return value if step is None or math.isfinite(value) else UNSCORED
        except Exception as error:       # raised again after optimize()
            failure.append(error)
            opt.force_stop()
            return math.inf

    opt.set_lower_bounds(list(lower))
    opt.set_upper_bounds(list(upper))
    opt.set_maxeval(ledger.budget)
    opt.set_stopval(ledger.stop_value)
    opt.set_min_objective(objective)
    x0 = start_point(lower, upper) if start is None else \
        [min(max(float(v), lo), hi) for v, lo, hi in zip(start, lower, upper)]
    if step is not None:
        opt.set_initial_step(initial_steps(x0, lower, upper, step))
    try:
        opt.optimize(x0)
    except (nlopt.RoundoffLimited, nlopt.ForcedStop):
        pass   # DIRECT-L may end on round-off; the best point so far stands
    if failure:
        raise failure[0]


def initial_steps(x0, lower, upper, step: float) -> list:
    """
    Return a local search's initial step per parameter: `step` of its range, or less.

    BOBYQA moves a start that lies within one step of a bound (and not on it) to one step
    from that bound, so its first throw would not be the start: such a coordinate's step is
    cut to half its distance to the bound.
    """
    steps = []
    for x, lo, hi in zip(x0, lower, upper):
        room = min(x - lo, hi - x)
        full = step * (hi - lo)
        steps.append(min(full, 0.5 * room) if 0.0 < room <= full else full)
    return steps


def _cma_es(evaluate, evaluate_batch, lower, upper, seed, ledger, start, step) -> None:
    import cma
    import numpy
    low, span = numpy.asarray(lower, float), numpy.asarray(upper, float) - lower
    unit_start = [0.5] * len(lower) if start is None else \
        list((numpy.asarray(start, float) - low) / span)
    restart = 0
    while not ledger.finished:
        options = {'bounds': [0.0, 1.0], 'seed': seed + restart * CMA_RESTART_SEED,
                   'verbose': -9}
        if restart:
            options['popsize'] = (4 + int(3 * math.log(len(lower)))) * 2 ** restart
        strategy = cma.CMAEvolutionStrategy(unit_start, step, options)
        while not strategy.stop() and not ledger.finished:
            unit = strategy.ask()
            points = [list(low + span * numpy.clip(u, 0.0, 1.0)) for u in unit]
            values = _generation(evaluate, evaluate_batch, points, ledger)
            if ledger.finished:
                return
            strategy.tell(unit, [v if math.isfinite(v) else UNSCORED for v in values])
        restart += 1


def _generation(evaluate, evaluate_batch, points, ledger) -> list:
    """Evaluate a generation in order up to the budget, a hit or a stop; its L* values."""
    values = []
    points = points[:ledger.budget - len(ledger.history)]
    for params, (value, hit), wall_s in _answers(evaluate, evaluate_batch, points, ledger):
        values.append(ledger.record(params, value, hit, wall_s).l_star)
        if ledger.finished:          # a hit: the rest of the generation is not counted
            break
    return values


def _answers(evaluate, evaluate_batch, points, ledger):
    """
    (params, (l_star, hit), wall_s) per point: all at once in a batch, else one by one.

    A stop request is honoured before the batch, or before each serial evaluation.
    """
    if evaluate_batch is not None:
        if not ledger.asked_to_stop():
            t0 = time.perf_counter()
            results = evaluate_batch(points)
            wall_s = (time.perf_counter() - t0) / max(len(points), 1)
            yield from ((params, answer, wall_s) for params, answer in zip(points, results))
        return
    for params in points:
        if ledger.asked_to_stop():
            return
        t0 = time.perf_counter()
        answer = evaluate(params)
        yield params, answer, time.perf_counter() - t0


def best_of(history, wall_s: float, stopped: bool = False) -> SearchResult:
    """Return the SearchResult of a list of Evaluations (no evaluation: L* infinite, no params)."""
    if not history:
        return SearchResult(0, [], math.inf, False, wall_s, stopped)
    best = min(history, key=lambda e: e.l_star)
    return SearchResult(evaluations=len(history), params=best.params, l_star=best.l_star,
                        hit=best.hit, wall_s=wall_s, stopped=stopped)
