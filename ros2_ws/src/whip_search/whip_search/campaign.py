"""
A campaign: several targets learned in one run, the hard ones from the easy ones' strikes.

The six targets lie at two radii in three directions. The near ones are cheap from nothing
(DIRECT-L, the study's search: 39-78 evaluations); the far ones, at the full reach of arm
and whip, are not (DIRECT-L: 170, 249 and a miss after 600). But a far target's hit lies a
few hundredths of each parameter's range from its near partner's strike, and BOBYQA
(NLopt's trust-region method on a quadratic model of L*), started at that strike, finds it
in about a hundred throws. So a campaign searches each near target from nothing and each
far target from its near partner's strike: BOBYQA's first throw is the strike (to an ulp:
NLopt's BOBYQA works in x / dx and back; a coordinate within one step of a bound gets a
shorter step, search.initial_steps, as BOBYQA would move it), and a search that ends
without a hit is followed by one with the next step, then from the next nearest strike,
and last by DIRECT-L from nothing. The outcome is sensitive to the initial step (a share
of each parameter's range): from DIRECT-L's strikes of targets 1-3, step 0.04 hits targets
4 and 5 in 93 and 89 throws and misses 6 (L* 0.052 after 150); 0.06 hits all three in 78,
104 and 143 (0.05, 0.07 and 0.08 miss target 6). The steps below are those pilot runs'
best. Measured too: a near strike found by BOBYQA (which stops at the first throw inside
the hit region, at its edge) is a poor start for the far partner (2 of 2 such transfers
failed), which is why near targets are not searched from each other. These pilot runs were
made on the six study targets and not logged (docs/beyond, section 3, says so).

The order: each near target, then its far partner; the seed permutes the near targets.
With every near target asked for, each far one starts from its partner whatever the
order, so the campaign is deterministic: every seed gives the same counts. Every
evaluation goes into one log (target, phase, parameters, L*), and an interrupted campaign
resumes: the logged evaluations are fed back.
"""
from dataclasses import dataclass, field
import itertools
from pathlib import Path
import time

from whip_common.limits import check_seed
from whip_common.study import NEAR_RADIUS, TARGETS
from whip_common.targets import target_position

from .evaluation_log import LogError
from .primitives import primitive, primitive_of
from .search import Evaluation, optimise, SearchStopped
from .target_search import default_log_path, LoggedEvaluations

CAMPAIGN_FORMAT = 1
MAX_TARGET_BUDGET = 600        # evaluations per target at most (the study's budget)
LOCAL_BUDGET = 150             # evaluations per local search
REPERTOIRE_TRIES = 5           # a repertoire's candidates thrown at most, before searching
# Initial steps of the local searches from a strike, in turn, by where the strike's target
# lies: the same target (adaptation), the same direction (a near and a far target), another.
LOCAL_STEPS = {'same target': (0.02, 0.05, 0.1), 'same direction': (0.06, 0.04, 0.02),
               'other direction': (0.06, 0.15)}


def campaign_order(targets, seed: int) -> list:
    """
    Near targets in an order the seed picks, each followed by its far partner if asked for.

    Seed s takes the s-th of the near targets' permutations (in itertools' order, cyclic),
    so that seeds 1-6 give six different orders of all six targets.
    """
    near = sorted(t for t in targets if TARGETS[t][0] == NEAR_RADIUS)
    orders = list(itertools.permutations(near))
    near = list(orders[(seed - 1) % len(orders)])
    order = []
    for target in near:
        order.append(target)
        partner = _partner(target)
        if partner in targets:
            order.append(partner)
    return order + sorted(set(targets) - set(order))


def _partner(target: int):
    """Return the far target in the near target's direction (or the near one of a far one)."""
    radius, azimuth, elevation = TARGETS[target]
    return next((t for t, (r, a, e) in TARGETS.items()
                 if (a, e) == (azimuth, elevation) and r != radius), None)


def relation(source: int, target: int) -> str:
    """How a strike's target lies to another: a key of LOCAL_STEPS."""
    if source == target:
        return 'same target'
    return 'same direction' if TARGETS[source][1:] == TARGETS[target][1:] else \
        'other direction'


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
        """Return the `per_target` entry of the campaign's JSON."""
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
        """Return the campaign's JSON: evaluations, per_target (keyed by target), all_hit ..."""
        return {'evaluations': self.evaluations,
                'per_target': {str(t): o.as_dict() for t, o in self.per_target.items()},
                'all_hit': self.all_hit, 'order': list(self.per_target),
                'wall_s': self.wall_s, 'replayed': self.replayed}


class Campaign:
    """
    Several targets in one run over any episode runner (see the module's docstring).

    `known` strikes ({target: Movement}, found before, e.g. on the model) start the
    campaign: with them, no target is searched from nothing first. `repertoires`
    ({target: Repertoire} built from a known strike) make a target's first throws the
    strike and the repertoire's candidates (adaptation.py).
    """

    def __init__(self, *, targets, episodes, seed: int = 1, budget: int = None,
                 log_path=None, resume: bool = False, known: dict = None,
                 repertoires: dict = None):
        """
        Check everything before anything is written; ValueError or LogError if wrong.

        `budget` is the whole campaign's (default MAX_TARGET_BUDGET per target). The
        movements searched are of the known strikes' family (the study's 9 numbers if none).
        """
        targets = [int(t) for t in targets]
        unknown = [t for t in targets if t not in TARGETS]
        if not targets or unknown or len(set(targets)) != len(targets):
            raise ValueError(f'a campaign needs distinct study targets 1-6, got {targets}')
        check_seed(seed)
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
        self.repertoires = {int(t): r for t, r in (repertoires or {}).items()}
        for target, repertoire in self.repertoires.items():
            repertoire.check_for(target, self.known.get(target), self.primitive.name)
        settings = {'campaign': CAMPAIGN_FORMAT, 'targets': self.order, 'seed': seed,
                    'max_evaluations': self.budget, 'backend': episodes.backend,
                    'control_period': float(episodes.control_period),
                    'local_budget': LOCAL_BUDGET,
                    'local_steps': {k: list(v) for k, v in LOCAL_STEPS.items()}}
        if self.known:
            settings['known'] = {str(t): v for t, v in sorted(self.known.items())}
            settings['primitive'] = self.primitive.name
        if self.repertoires:
            settings['repertoires'] = {str(t): r.sha256 for t, r in
                                       sorted(self.repertoires.items())}
            settings['repertoire_tries'] = REPERTOIRE_TRIES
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
        self.evaluations.start()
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
        """Search one target: near ones from nothing, far ones from the known strikes."""
        cap = min(MAX_TARGET_BUDGET, self.budget - self._count)

        def left():
            return cap - outcome.evaluations
        if target in self.repertoires:
            self._throw_repertoire(target, outcome, self.repertoires[target], left)
            self._local(target, outcome, 'the best throw', None, LOCAL_STEPS['same target'],
                        left)
        if self._strikes and (TARGETS[target][0] != NEAR_RADIUS or self.known):
            for source in sorted(self._strikes, key=lambda t: (target_distance(t, target), t)):
                self._local(target, outcome, f'T{source}', self._strikes[source],
                            LOCAL_STEPS[relation(source, target)], left)
        if not outcome.hit and left() > 0:
            self._search(target, outcome, 'global', left(), 'direct-l')
        if outcome.hit:
            self._strikes[target] = outcome.params

    def _local(self, target, outcome, name, start, steps, left) -> None:
        """BOBYQA from `start` (None: the best throw so far), a search per step, until a hit."""
        for step in steps:
            if outcome.hit or left() <= 0:
                return
            self._search(target, outcome, f'local from {name} step {step:g}',
                         min(left(), LOCAL_BUDGET), 'bobyqa',
                         start=outcome.params if start is None else start, step=step)

    def _throw_repertoire(self, target, outcome, repertoire, left) -> None:
        """Throw the known strike, then the repertoire's candidates in turn, until a hit."""
        strike_l_star, _ = self._evaluate(target, outcome, 'strike', self.known[target])
        thrown = {}                                 # candidate index -> its L* here
        while not outcome.hit and left() > 0 and len(thrown) < REPERTOIRE_TRIES:
            index = repertoire.next_candidate(strike_l_star, thrown)
            if index is None:
                return
            candidate = repertoire.candidates[index]
            thrown[index], _ = self._evaluate(target, outcome, f'repertoire: {candidate["whip"]}',
                                              candidate['params'])

    def _search(self, target, outcome, phase, budget, optimiser, start=None, step=None):
        """One search of the target (DIRECT-L from nothing, or BOBYQA from `start`)."""
        family = self.primitive
        result = optimise(lambda p: self._evaluate(target, outcome, phase, p), optimiser,
                          self.seed, family.lower, family.upper, budget,
                          should_stop=self._should_stop, start=start, step=step)
        if result.stopped:
            raise SearchStopped()

    def _evaluate(self, target, outcome, phase, params):
        """(l_star, hit) of one throw at a target: replayed from the log, or an episode."""
        if self._should_stop():
            raise SearchStopped()
        t0 = time.perf_counter()
        params = [float(v) for v in params]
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
    """Return a campaign's result from its log (LogError if it is not a campaign's)."""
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
