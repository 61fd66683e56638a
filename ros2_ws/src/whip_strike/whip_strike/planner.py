"""
Planning a strike in simulation: the atlas's nearest passes, then Newton steps on a model.

A movement's sweep passes a target at some distance d, at one scored node and one
instant (the nearest pass). Near that pass the sweep is a surface, and the target lies
off it along the normal n = (target - pass) / d. Moving the parameters moves that point
of the surface (the same node at the same instant) by J dtheta, so the step that brings
the surface to the target, to first order and with the least change, is

    dtheta = d g / |g|^2,   g = n . J   (9 numbers, by forward differences: 9 episodes),

taken in the box scaled to [0, 1] and within a trust region (parameters at a bound the
step would cross are held): a step that does not bring the pass nearer is halved and
tried again; one that does is taken and the region grows.
This is Gauss-Newton on one residual, the signed distance along the normal; the target is
reached when a node passes within AIM of it (a hit needs HIT_DISTANCE, 0.05 m; AIM leaves
a margin for a whip that is not the model).

The planner starts from the movements given (e.g. the best throw so far) and the atlas's
nearest passes, simulated in turn until one is within AIM (then it is the plan) or all
are; Newton steps then go from the nearest, and a start whose steps stall gives way to
the next, for DESCENT_SHARE of the budget. Where they end short of the aim (near the edge
of the reach the sweep is no smooth surface), BOBYQA polishes the nearest movement found,
on the model's nearest pass, with the budget left. Every episode is simulated on the
planner's own model (a Simulator): a plan never looks at a plant. A forward difference
runs only as far as the pass it moves (the rest of its sweep is not read).
"""
from dataclasses import dataclass, field
import math

import numpy as np
from whip_common.movement import Movement
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
from whip_search.search import optimise, SearchStopped

from .atlas import CELL, MAX_SHELL
from .simulator import HIT_DISTANCE

AIM = 0.04                 # m: a plan is done when the model's nearest pass is this near
CANDIDATES = 4             # the atlas's nearest passes simulated as starts
DIFFERENCE_STEP = 0.005    # forward-difference step, a share of each parameter's range
TRUST_START = 0.1          # trust region (largest change of any scaled parameter)
TRUST_MIN = 0.005
TRUST_MAX = 0.3
PLAN_BUDGET = 200          # simulated episodes a plan may take
DESCENT_SHARE = 0.4        # of the budget the Newton steps may take before the polish
POLISH_STEP = 0.02         # BOBYQA's initial step (a share of each range); 0: no polish
STALL_GAIN = 0.1           # a step that brings the pass less than this share nearer is weak
STALL_STEPS = 2            # weak steps in a row end a start
LOW, HIGH = np.asarray(LOWER_BOUNDS), np.asarray(UPPER_BOUNDS)
SPAN = HIGH - LOW


class BeyondTheAtlas(ValueError):
    """Nothing to plan from: no movement of the atlas passes near the target, no start given."""


@dataclass(frozen=True)
class PlannerSettings:
    """What a plan depends on besides the model and the atlas (a strike log records it)."""

    aim: float = AIM
    candidates: int = CANDIDATES
    budget: int = PLAN_BUDGET
    difference_step: float = DIFFERENCE_STEP
    trust_start: float = TRUST_START
    descent_share: float = DESCENT_SHARE
    polish_step: float = POLISH_STEP

    def check(self) -> 'PlannerSettings':
        """Return self, or raise ValueError naming a setting out of its range."""
        ranges = {'aim': (1e-4, 0.05), 'candidates': (1, 64), 'budget': (10, 10_000),
                  'difference_step': (1e-5, 0.1), 'trust_start': (TRUST_MIN, TRUST_MAX),
                  'descent_share': (0.05, 1.0), 'polish_step': (0.0, 0.5)}
        for name, (low, high) in ranges.items():
            value = getattr(self, name)
            if not low <= value <= high:
                raise ValueError(f'planner {name} must be in [{low}, {high}], got {value}')
        return self


@dataclass
class Plan:
    """A planned movement, its nearest pass on the model, and the episodes it took."""

    params: tuple
    distance: float
    episodes: int
    starts: int = 0                       # starts tried
    history: list = field(default_factory=list)   # (purpose, params, distance) per episode

    @property
    def hit(self) -> bool:
        """Whether the plan hits on its model."""
        return self.distance <= HIT_DISTANCE


def _step(theta, gradient, distance: float) -> np.ndarray:
    """
    Return the least change of the scaled parameters that moves the pass by `distance`.

    Parameters at a bound that the step would push past are held (an active set): the
    step is the least one in the others.
    """
    free = np.ones(len(theta), bool)
    for _ in range(len(theta)):
        g = np.where(free, gradient, 0.0)
        if not np.any(g):
            return np.zeros(len(theta))
        step = distance * g / float(g @ g)
        blocked = free & (((theta <= LOW) & (step < 0)) | ((theta >= HIGH) & (step > 0)))
        if not np.any(blocked):
            return step
        free &= ~blocked
    return np.zeros(len(theta))


class Planner:
    """Plans movements to targets on one Simulator, from an atlas's nearest passes."""

    def __init__(self, simulator, atlas=None, settings: PlannerSettings = PlannerSettings(),
                 on_episode=None, should_stop=None):
        """
        Plan on `simulator` (its whip model); `atlas` gives starts (None: only those given).

        `on_episode(purpose, params, distance)` hears of every simulated episode;
        `should_stop()` ends a plan early (SearchStopped from the caller's side).
        """
        self.simulator, self.atlas, self.settings = simulator, atlas, settings.check()
        self.aim, self.budget = settings.aim, settings.budget
        self._on_episode = on_episode or (lambda purpose, params, distance: None)
        self._should_stop = should_stop or (lambda: False)

    def plan(self, xyz, starts=()) -> Plan:
        """Return the best movement found for the target (a hit within AIM if one was)."""
        xyz = np.asarray(xyz, float)
        self._plan = Plan((), math.inf, 0)
        self._xyz, self._limit = xyz, self.budget
        pool = [tuple(float(v) for v in s) for s in starts]
        if self.atlas is not None:
            pool += [c.params for c in self.atlas.nearest(xyz, self.settings.candidates)]
        if not pool:
            raise BeyondTheAtlas(
                f'no movement of the atlas passes within {MAX_SHELL * CELL:.2f} m of the target '
                f'({", ".join(f"{v:.3f}" for v in xyz)}): plan from an atlas that covers it '
                '(whip atlas build; whip atlas info shows what one covers)')
        tried = []
        for params in dict.fromkeys(pool):          # in order, without repeats
            if self._left() <= 0 or self._plan.distance <= self.aim:
                break                               # a start within the aim: the plan
            tried.append((self._sweep('start', params), params))
        tried.sort(key=lambda item: item[0][1].distance)
        self._limit = round(self.settings.descent_share * self.budget)
        for (sweep, nearest), params in tried:
            if self._plan.distance <= self.aim or self._left() <= 0:
                break
            self._plan.starts += 1
            self._descend(np.asarray(params), sweep, nearest)
        self._limit = self.budget
        if self._plan.distance > self.aim and self.settings.polish_step and self._left() > 0:
            self._polish()
        return self._plan

    def _polish(self) -> None:
        """BOBYQA on the model's nearest pass from the nearest movement found, until the aim."""
        def evaluate(params):
            _, nearest = self._sweep('polish', params)
            return max(nearest.distance - self.aim, 0.0), nearest.distance <= self.aim
        optimise(evaluate, 'bobyqa', lower=LOWER_BOUNDS, upper=UPPER_BOUNDS,
                 max_evaluations=self._left(), should_stop=self._should_stop,
                 start=list(self._plan.params), step=self.settings.polish_step)
        if self._should_stop():
            raise SearchStopped()

    # -- Newton steps -------------------------------------------------------------------
    def _descend(self, theta, sweep, nearest) -> None:
        """
        Gauss-Newton steps from one start until the aim, a stall or the budget.

        A start stalls when its trust region shrinks below TRUST_MIN, or when STALL_STEPS
        steps in a row each bring the pass less than STALL_GAIN of the way nearer.
        """
        trust, weak = self.settings.trust_start, 0
        while nearest.distance > self.aim and self._left() > len(theta):
            gradient = self._gradient(theta, sweep, nearest)
            if gradient is None:
                return
            step = _step(theta, gradient, nearest.distance)
            if not np.any(step):
                return
            while True:
                scaled = step * min(1.0, trust / max(np.abs(step).max(), 1e-12))
                candidate = np.clip(theta + scaled * SPAN, LOW, HIGH)
                if self._left() <= 0:
                    return
                new_sweep, new_nearest = self._sweep('step', candidate)
                if new_nearest.distance < nearest.distance:
                    gain = 1.0 - new_nearest.distance / nearest.distance
                    weak = weak + 1 if gain < STALL_GAIN else 0
                    theta, sweep, nearest = candidate, new_sweep, new_nearest
                    trust = min(TRUST_MAX, 2 * trust)
                    break
                trust /= 2
                if trust < TRUST_MIN:
                    return
            if weak >= STALL_STEPS:
                return

    def _gradient(self, theta, sweep, nearest):
        """G = n . d(point)/d(scaled params) at the nearest pass; None if it cannot be had."""
        normal = (self._xyz - np.asarray(nearest.point)) / max(nearest.distance, 1e-12)
        h = self.settings.difference_step
        signs, moves = [], []
        for j in range(len(theta)):
            signs.append(1.0 if theta[j] + h * SPAN[j] <= HIGH[j] else -1.0)
            moved = theta.copy()
            moved[j] += signs[j] * h * SPAN[j]
            moves.append(tuple(float(v) for v in moved))
        if self._left() < len(moves):          # the descent leaves room for all of them
            return None
        # Independent episodes: the simulator may run them side by side.
        probes = self.simulator.probes(moves, self._xyz, nearest.step, nearest.node,
                                       self._should_stop)
        gradient, taken = np.zeros(len(theta)), 0
        for j, (params, (passed, point)) in enumerate(zip(moves, probes)):
            self._record('difference', params, passed.distance)
            taken += 1
            if point is not None:
                gradient[j] = normal @ (np.asarray(point) - np.asarray(nearest.point)) / (
                    signs[j] * h)
        if taken < len(moves):
            raise SearchStopped()
        return gradient if np.any(gradient) else None

    def _sweep(self, purpose, params):
        """Simulate one movement: (Sweep, its nearest pass to the target)."""
        if self._should_stop():
            raise SearchStopped()
        params = tuple(float(v) for v in params)
        sweep = self.simulator.sweep(Movement.from_params(params))
        nearest = sweep.nearest(self._xyz)
        self._record(purpose, params, nearest.distance)
        return sweep, nearest

    def _record(self, purpose, params, distance) -> None:
        """Count one simulated episode, keep the nearest pass so far, tell on_episode."""
        plan = self._plan
        plan.episodes += 1
        plan.history.append((purpose, params, distance))
        if distance < plan.distance:
            plan.params, plan.distance = params, distance
        self._on_episode(purpose, params, distance)

    def _left(self) -> int:
        """Return the episodes left: of the descents' share while they run, else the budget."""
        return self._limit - self._plan.episodes
