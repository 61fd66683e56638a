"""
The study beyond the paper (`whip beyond`): its runs, model perturbations, robust search.

No ROS. Every search is a worker job (whip_search.pool's Pool.run) that writes its own log,
so a run found complete in the log directory is read, not searched again, and an
interrupted one is resumed from its log.
"""
from dataclasses import dataclass, replace
import json
import math
from pathlib import Path

import numpy as np
from whip_common.movement import Movement
from whip_common.targets import target_position
from whip_search.episode import EpisodeRunner
from whip_search.evaluation_log import EvaluationLog, log_exists, log_file, LogError, read_log
from whip_search.pool import episode_runner
from whip_search.primitives import primitive
from whip_search.search import optimise, OPTIMISERS
from whip_search.target_search import SearchFinished, SearchSpec, TargetSearch
from whip_sim.model import ModelParams
from whip_sim.plant import WhipPlant

TARGETS = (1, 2, 3, 4, 5, 6)
SEEDS = (1, 2, 3, 4, 5)
COMPARED = ('cma-es', 'crs2-lm')   # the stochastic optimisers compared with DIRECT-L
PRIMITIVE_SEEDS = SEEDS      # CMA-ES seeds of the richer primitives on target 6
BUDGET = 600                 # evaluations of every search (the study's DIRECT-L budget)
EARLY_BUDGET = 200           # every search is also read at this budget
DIRECT_L_BUDGET = BUDGET
RICHER_PRIMITIVES = ('double', 'impedance')
MOVEMENT_FILE = 'target6-movement.json'   # the simplest target-6 hit, in the report's directory
ADAPTATION_BUDGET = 50       # throws an adaptation to a perturbed whip may take
CAMPAIGN_BUDGET = None       # a campaign's budget (None: the campaign's own, 600 a target)
# Model error a real whip has: these WhipParams fields, scaled one at a time or jointly.
PERTURBED = ('node_mass', 'stiffness', 'damping', 'link_length')
ONE_AT_A_TIME = (0.8, 0.9, 1.1, 1.2)
JOINT_MODELS = 24            # jointly sampled models, each factor uniform in +-JOINT_RANGE
JOINT_RANGE = 0.2
JOINT_SEED = 2026
# Robust search: CMA-ES about the nominal optimum, L* averaged over training models.
ROBUST_MODELS = 8
ROBUST_SEED = 7
ROBUST_BUDGET = 40
ROBUST_STEP = 0.03           # initial CMA-ES step in the box scaled to [0, 1]


@dataclass(frozen=True)
class Run:
    """One search of the study: target, optimiser, seed and primitive, and its budget."""

    target: int
    optimiser: str
    seed: int
    primitive: str
    budget: int

    @property
    def name(self) -> str:
        seed = f'-s{self.seed}' if OPTIMISERS[self.optimiser].stochastic else ''
        return f'{self.optimiser}-{self.primitive}-t{self.target}{seed}'

    @property
    def spec(self) -> SearchSpec:
        return SearchSpec(self.optimiser, self.seed, self.primitive)


def optimiser_runs():
    """
    Return the optimiser table: CMA-ES and CRS2-LM, 5 seeds each, every target.

    Every search has DIRECT-L's 600 (the paper's runs, docs/paper/logs) and is also read at
    200 (the same as a 200 run: a budget only cuts a search short, and an old 200 log is
    extended when resumed with 600).
    """
    return [Run(t, o, s, 'single', BUDGET) for t in TARGETS for o in COMPARED for s in SEEDS]


def primitive_runs():
    """
    Target 6 with the richer primitives: DIRECT-L and CMA-ES (5 seeds), 600 each.

    CRS2-LM is left out here: its first 10 (n + 1) points are uniform random (160 for the
    15-parameter primitive), a random search for a quarter of the budget.
    """
    runs = []
    for name in RICHER_PRIMITIVES:
        runs.append(Run(6, 'direct-l', 1, name, DIRECT_L_BUDGET))
        runs += [Run(6, 'cma-es', s, name, BUDGET) for s in PRIMITIVE_SEEDS]
    return runs


def campaign_job(job):
    """
    Worker job: a campaign for one seed, into its log (resumed); returns the log.

    The job carries its targets and budget (a worker imports this module afresh).
    """
    runner = episode_runner()
    from whip_search.campaign import Campaign
    seed, targets, budget, log_path = job
    Campaign(targets=targets, episodes=runner, seed=seed, budget=budget, log_path=log_path,
             resume=True).run()
    return log_path


def adaptation_job(job):
    """
    Worker job: adapt a model strike to a perturbed whip (resumed); returns the log.

    With a repertoire (its file's JSON object, or None) its candidates come first.
    """
    from whip_search.adaptation import adaptation
    from whip_search.repertoire import Repertoire
    target, movement, factors, budget, log_path, repertoire = job
    adaptation(target=target, strike=Movement.from_json(movement),
               episodes=_perturbed.runner(factors), budget=budget, log_path=log_path,
               resume=True,
               repertoire=Repertoire.from_dict(repertoire) if repertoire else None).run()
    return log_path


def full_reach(factors: dict = None) -> float:
    """Arm plus whip fully extended (m), the whip's links scaled by factors['link_length']."""
    whip = perturbed_params(factors or {}).whip
    arm = ModelParams().arm
    return arm.upper_arm_length + arm.forearm_length + whip.nodes * whip.link_length


HIT_DISTANCE = ModelParams().target_radius + ModelParams().whip.node_radius   # m


def reachable(target: int, factors: dict = None) -> bool:
    """
    Whether any movement can bring the whip's tip within a hit of the target.

    A hit needs a node centre within target radius + node radius of the target's centre,
    and no node gets farther from the shoulder than the full reach.
    """
    return full_reach(factors) + HIT_DISTANCE >= math.dist((0, 0, 0), target_position(target))


def wilson_interval(hits: int, count: int, z: float = 1.96) -> tuple:
    """Return the 95% Wilson score interval of a hit rate (0, 1 for no count)."""
    if count == 0:
        return 0.0, 1.0
    rate = hits / count
    centre = (rate + z * z / (2 * count)) / (1 + z * z / count)
    half = z * math.sqrt(rate * (1 - rate) / count + z * z / (4 * count * count)) / \
        (1 + z * z / count)
    return max(0.0, centre - half), min(1.0, centre + half)


def search_job(job):
    """Worker job: one Run into its log (resumed if interrupted); returns the log path."""
    runner = episode_runner()
    run, log_path = job
    try:
        TargetSearch(target=run.target, episodes=runner, budget=run.budget, spec=run.spec,
                     log_path=log_path, resume=True).run()
    except SearchFinished:
        pass
    return log_path


@dataclass(frozen=True)
class RunResult:
    """What a search log says: evaluations, the first hit, the best movement."""

    evaluations: int
    first_hit: int           # evaluation number of the first hit, 0 if none
    best_l_star: float
    best_params: list


def read_run(log_path, budget=None) -> tuple:
    """(RunResult, records) of a log, read up to `budget` evaluations."""
    _, records = read_log(log_path)
    records = records[:budget] if budget else records
    if not records:
        raise LogError(f'{log_path}: no evaluations')
    return summarise(records), records


def summarise(records) -> RunResult:
    """Return the RunResult of a search's evaluation records (at least one)."""
    hits = [r['evaluation'] for r in records if r['hit']]
    best = min(records, key=lambda r: r['l_star'])
    return RunResult(len(records), hits[0] if hits else 0, best['l_star'], best['params'])


def log_complete(log_path, budget) -> bool:
    """Whether a log holds a finished search (a hit, or the whole budget)."""
    try:
        _, records = read_log(log_path)
    except LogError:
        return False
    return bool(records) and (records[-1]['hit'] or len(records) >= budget)


# -- model error -----------------------------------------------------------------------------
def one_at_a_time_models():
    """[(label, factors)]: each perturbed field scaled by each of ONE_AT_A_TIME."""
    return [(f'{name} x{factor}', {name: factor})
            for name in PERTURBED for factor in ONE_AT_A_TIME]


def joint_models(count: int, seed=JOINT_SEED, spread=JOINT_RANGE):
    """[(label, factors)]: every field scaled at once, uniform in 1 +- spread."""
    rng = np.random.default_rng(seed)
    return [(f'joint {k + 1}', {name: float(v) for name, v in
                                zip(PERTURBED, rng.uniform(1 - spread, 1 + spread,
                                                           len(PERTURBED)))})
            for k in range(count)]


def perturbed_params(factors: dict) -> ModelParams:
    """Return the study's model with the whip's fields scaled by `factors`."""
    nominal = ModelParams()
    return replace(nominal, whip=replace(nominal.whip, **{
        name: getattr(nominal.whip, name) * factor for name, factor in factors.items()}))


class PerturbedRunners:
    """
    An EpisodeRunner per perturbed model; the controller keeps its nominal model.

    The controller's gravity compensation uses the nominal whip mass, as a robot's would:
    it does not know the real whip.
    """

    def __init__(self):
        self._runners = {}

    def runner(self, factors: dict) -> EpisodeRunner:
        """Return the runner of a perturbed whip (kept)."""
        key = tuple(sorted(factors.items()))
        if key not in self._runners:
            self._runners[key] = EpisodeRunner(WhipPlant(perturbed_params(factors)))
        return self._runners[key]

    def run(self, factors: dict, movement: Movement, xyz):
        return self.runner(factors).run(movement, xyz)


_perturbed = PerturbedRunners()


def perturbed_job(job):
    """Worker job: (movement JSON, target, factors) -> (L*, hit) on the perturbed model."""
    movement, target, factors = job
    result = _perturbed.run(factors, Movement.from_json(movement), target_position(target))
    return result.l_star, result.hit


def robustness_jobs(movements: dict, models):
    """Jobs for every (movement key, model): {key: (Movement, target)} x [(label, f)]."""
    return [(key, label, (movement.to_json(), target, factors))
            for key, (movement, target) in movements.items() for label, factors in models]


# -- robust search -----------------------------------------------------------------------------
def robust_search_job(job):
    """
    Worker job: CMA-ES about a nominal optimum, minimising L* averaged over models.

    The objective is the mean L* over the training `models` (factor dicts; 0 when all of
    them hit); the search starts at the nominal movement with a small step and stops when
    every training model is hit or after `budget` evaluations. Returns the log path.
    """
    target, params, prim, log_path, models, budget = job
    log_path = Path(log_path)
    settings = {'robust_search': True, 'target': target, 'start': list(params),
                'primitive': prim, 'models': models, 'budget': budget,
                'step': ROBUST_STEP, 'seed': 1}
    if log_exists(log_path):
        logged_settings, records = read_log(log_path)
        if logged_settings == settings and (len(records) >= budget
                                            or (records and records[-1]['hit'])):
            return log_path
        log_file(log_path).unlink()
    family = primitive(prim)
    xyz = target_position(target)
    log = EvaluationLog(log_path, settings)

    def evaluate(candidate):
        movement = family.movement(candidate)
        scores = [_perturbed.run(f, movement, xyz).l_star for f in models]
        return sum(scores) / len(scores), all(s == 0.0 for s in scores)

    def record(evaluation):
        log.write({'evaluation': evaluation.number, 'params': evaluation.params,
                   'l_star': evaluation.l_star, 'hit': evaluation.hit,
                   'wall_s': evaluation.wall_s})

    try:
        optimise(evaluate, 'cma-es', 1, family.lower, family.upper, budget,
                 on_evaluation=record, start=params, step=ROBUST_STEP)
    finally:
        log.close()
    return log_path


def robust_search_settings():
    """(training models, budget) of the robust searches."""
    return [f for _, f in joint_models(ROBUST_MODELS, ROBUST_SEED)], ROBUST_BUDGET


def write_movement(path, movement: Movement, note: str) -> None:
    """Return a movement JSON file (docs/beyond/README.md documents the format)."""
    Path(path).write_text(json.dumps({**movement.to_json(), 'note': note}, indent=2) + '\n')


def hit_rate(results) -> float:
    return sum(hit for _, hit in results) / len(results) if results else math.nan
