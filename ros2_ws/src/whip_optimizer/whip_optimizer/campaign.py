"""A campaign: several targets learned in one run, each from what the earlier ones found.

The six strikes are neighbours (one arm, one whip, targets at two radii and three
directions), and the hard ones, at the full reach of arm and whip, lie close to the easy
ones in movement space. So a campaign searches one target from nothing (DIRECT-L, the
study's), then each next target locally from the strikes found so far:

1. the known strikes, nearest target first, are thrown at the new target as they are
   (a strike at a far target also hits the near target in the same direction);
2. then BOBYQA (NLopt's trust-region method on a quadratic model of L*) starts from the
   best of them, with a small initial step and then a larger one, a few tens of
   evaluations each: a far target's hit lies a few hundredths of each range away from
   its near neighbour's;
3. only if that fails, DIRECT-L from nothing with what is left of the budget.

The order: the near targets first, each followed by its far partner; the seed permutes
the near targets (so seeds differ in which target is searched from nothing). Every
evaluation goes into one log (target, phase, parameters, L*), and an interrupted campaign
resumes: it is deterministic for its seed, so the logged evaluations are fed back.
"""
import random
import time
from dataclasses import dataclass, field
from pathlib import Path

from whip_common.study import TARGETS
from whip_common.targets import target_position

from .evaluation_log import LogError
from .primitives import primitive, primitive_of
from .search import Evaluation, SearchStopped, optimise
from .target_search import LoggedEvaluations, default_log_path

CAMPAIGN_FORMAT = 1
MAX_TARGET_BUDGET = 600        # evaluations per target at most (the study's budget)
STRIKES_TRIED = 2              # known strikes thrown as they are at a new target
# Local searches per target: (initial step as a share of each range, evaluations).
LOCAL_SEARCHES = ((0.02, 60), (0.06, 60), (0.02, 60), (0.06, 60))


def campaign_order(targets, seed: int) -> list:
    """Near targets in a seeded order, each followed by its far partner if asked for."""
    near = sorted(t for t in targets if TARGETS[t][0] == min(r for r, _, _ in TARGETS.values()))
    random.Random(seed).shuffle(near)
    order = []
    for target in near:
        order.append(target)
        partner = _partner(target)
        if partner in targets:
            order.append(partner)
    return order + sorted(set(targets) - set(order))


def _partner(target: int):
    """The far target in the near target's direction (or the near one of a far one)."""
    radius, azimuth, elevation = TARGETS[target]
    return next((t for t, (r, a, e) in TARGETS.items()
                 if (a, e) == (azimuth, elevation) and r != radius), None)


def target_distance(a: int, b: int) -> float:
    """How far two targets lie apart (m), for choosing which strike to start from."""
    return sum((x - y) ** 2 for x, y in zip(target_position(a), target_position(b))) ** 0.5


@dataclass
class TargetOutcome:
    """What a campaign spent on one target and found."""

    target: int
    evaluations: int = 0
    hit: bool = False
    l_star: float = float('inf')
    params: list = field(default_factory=list)

    def as_dict(self) -> dict:
        """The `per_target` entry of the campaign's JSON."""
        return {'evaluations': self.evaluations, 'hit': self.hit, 'l_star': self.l_star,
                'params': list(self.params)}


@dataclass
class CampaignResult:
    """The whole campaign: evaluations in all, per target, whether all were hit."""

    evaluations: int
    per_target: dict                # target -> TargetOutcome, in the campaign's order
    wall_s: float
    stopped: bool = False
    replayed: int = 0

    @property
    def all_hit(self) -> bool:
        """Whether every target was hit."""
        return all(outcome.hit for outcome in self.per_target.values())

    def as_dict(self) -> dict:
        """The campaign's JSON: evaluations, per_target (keyed by target), all_hit ..."""
        return {'evaluations': self.evaluations,
                'per_target': {str(t): o.as_dict() for t, o in self.per_target.items()},
                'all_hit': self.all_hit, 'order': list(self.per_target),
                'wall_s': self.wall_s, 'replayed': self.replayed}


class Campaign:
    """Several targets in one run over any episode runner (see the module's docstring).

    `known` strikes ({target: Movement}, found before, e.g. on the model) start the
    campaign: with them, no target is searched from nothing first. An adaptation to a whip
    that is not the model is a one-target campaign from the model's strike.
    """

    def __init__(self, *, targets, episodes, seed: int = 1, budget: int = None,
                 log_path=None, resume: bool = False, known: dict = None):
        """Check everything before anything is written; ValueError or LogError if wrong.

        `budget` is the whole campaign's (default MAX_TARGET_BUDGET per target). The
        movements searched are of the known strikes' family (the study's 9 numbers if none).
        """
        targets = [int(t) for t in targets]
        unknown = [t for t in targets if t not in TARGETS]
        if not targets or unknown or len(set(targets)) != len(targets):
            raise ValueError(f'a campaign needs distinct study targets 1-6, got {targets}')
        if not 1 <= seed < 2**31:
            raise ValueError(f'seed must be in 1..{2**31 - 1}, got {seed}')
        self.order = campaign_order(targets, seed)
        self.seed, self.episodes = seed, episodes
        self.budget = budget or MAX_TARGET_BUDGET * len(targets)
        if not 1 <= self.budget <= MAX_TARGET_BUDGET * len(targets):
            raise ValueError(f'a campaign budget must be in 1..{MAX_TARGET_BUDGET} per target, '
                             f'got {self.budget}')
        known = dict(known or {})
        families = {primitive_of(m).name for m in known.values()} or {'single'}
        if len(families) > 1:
            raise ValueError(f'known strikes of different primitives: {sorted(families)}')
        self.primitive = primitive(families.pop())
        self.known = {int(t): self.primitive.vector(m) for t, m in known.items()}
        settings = {'campaign': CAMPAIGN_FORMAT, 'targets': self.order, 'seed': seed,
                    'max_evaluations': self.budget, 'backend': episodes.backend,
                    'control_period': float(episodes.control_period),
                    'local_searches': [list(s) for s in LOCAL_SEARCHES],
                    'strikes_tried': STRIKES_TRIED}
        if self.known:
            settings['known'] = {str(t): v for t, v in sorted(self.known.items())}
            settings['primitive'] = self.primitive.name
        path = log_path or default_log_path('campaign')
        self.evaluations = LoggedEvaluations(path, settings, resume)
        self.log_path = self.evaluations.log_path

    def run(self, on_evaluation=None, should_stop=None) -> CampaignResult:
        """Learn every target in turn; `on_evaluation(target, Evaluation)` after each throw."""
        start = time.perf_counter()
        self._count, self._on_evaluation = 0, on_evaluation
        self._should_stop = should_stop or (lambda: False)
        self._strikes = dict(self.known)                # target -> params of its hit
        outcomes = {t: TargetOutcome(t) for t in self.order}
        stopped = False
        self.evaluations.open()
        try:
            for target in self.order:
                try:
                    self._learn(target, outcomes[target])
                except SearchStopped:
                    stopped = True
                    break
        finally:
            self.evaluations.close()
        return CampaignResult(self._count, outcomes, time.perf_counter() - start, stopped,
                              self.evaluations.replayed)

    # -- one target ----------------------------------------------------------------------
    def _learn(self, target: int, outcome: TargetOutcome) -> None:
        cap = min(MAX_TARGET_BUDGET, self.budget - self._count)

        def left():
            return cap - outcome.evaluations
        if not self._strikes:
            self._search(target, outcome, 'global', left(), 'direct-l')
        else:
            self._throw_strikes(target, outcome, left())
            for k, (step, budget) in enumerate(LOCAL_SEARCHES):
                if outcome.hit or left() <= 0:
                    break
                self._search(target, outcome, f'local{k + 1}', min(left(), budget), 'bobyqa',
                             start=outcome.params, step=step)
            if not outcome.hit and left() > 0:
                self._search(target, outcome, 'global', left(), 'direct-l')
        if outcome.hit:
            self._strikes[target] = outcome.params

    def _throw_strikes(self, target, outcome, left) -> None:
        """The nearest known strikes, thrown at the target as they are.

        Side by side when the episodes have a pool; the first hit ends the phase, as in a
        serial run (a later throw is neither counted nor logged).
        """
        nearest = sorted(self._strikes, key=lambda t: target_distance(t, target))
        throws = [[float(v) for v in self._strikes[t]]
                  for t in nearest[:min(STRIKES_TRIED, left)]]
        answers = []
        for params in throws:
            answer = self.evaluations.replay(params, target=target, phase='strikes')
            if answer is None:
                break
            answers.append(answer)
            if answer[1]:
                break
        rest = [] if answers and answers[-1][1] else throws[len(answers):]
        if rest and hasattr(self.episodes, 'run_batch'):
            results = self.episodes.run_batch([self.primitive.movement(p) for p in rest],
                                              target_position(target))
            answers += [self.evaluations.score(r) for r in results]
        for k, params in enumerate(throws):
            self._evaluate(target, outcome, 'strikes', params,
                           answers[k] if k < len(answers) else None)
            if outcome.hit:
                return

    def _search(self, target, outcome, phase, budget, optimiser, start=None, step=None):
        """One search of the target (DIRECT-L from nothing, or BOBYQA from `start`)."""
        family = self.primitive
        result = optimise(lambda p: self._evaluate(target, outcome, phase, p), optimiser,
                          self.seed, family.lower, family.upper, budget,
                          should_stop=self._should_stop, start=start, step=step)
        if result.stopped:
            raise SearchStopped()

    def _evaluate(self, target, outcome, phase, params, answer=None):
        """(l_star, hit) of one throw at a target: replayed from the log, or an episode.

        `answer`, if given, is the throw's (l_star, hit) already (a batch, or replayed).
        """
        if self._should_stop():
            raise SearchStopped()
        t0 = time.perf_counter()
        params = [float(v) for v in params]
        if answer is None:
            answer = self.evaluations.replay(params, target=target, phase=phase)
        if answer is None:
            result = self.episodes.run(self.primitive.movement(params), target_position(target))
            answer = self.evaluations.score(result)
        l_star, hit = answer
        self._count += 1
        outcome.evaluations += 1
        if l_star < outcome.l_star:
            outcome.l_star, outcome.params, outcome.hit = l_star, params, hit
        wall_s = time.perf_counter() - t0
        self.evaluations.write(self._count, {'target': target, 'phase': phase,
                                             'params': params, 'l_star': l_star, 'hit': hit,
                                             'wall_s': wall_s})
        if self._on_evaluation:
            self._on_evaluation(target, Evaluation(self._count, params, l_star, hit, wall_s))
        return answer


def read_campaign(log_path) -> CampaignResult:
    """A campaign's result from its log (LogError if it is not a campaign's)."""
    from .evaluation_log import read_log
    settings, records = read_log(Path(log_path))
    if not settings or 'campaign' not in settings:
        raise LogError(f'{log_path} is not a campaign log')
    outcomes = {t: TargetOutcome(t) for t in settings['targets']}
    for record in records:
        outcome = outcomes[record['target']]
        outcome.evaluations += 1
        if record['l_star'] < outcome.l_star:
            outcome.l_star, outcome.params = record['l_star'], record['params']
            outcome.hit = record['hit']
    return CampaignResult(len(records), outcomes, sum(r.get('wall_s', 0.0) for r in records))
