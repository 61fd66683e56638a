"""
`whip beyond`, section 6: the model's strikes adapted to whips that are not the model.

Two ways, over the same cases (each joint whip that can reach the target): BOBYQA about
the strike (`whip adapt`), and a repertoire first (`whip adapt --repertoire`): the strikes
adapted to the other whips, tried in turn. A case's own whip is left out of the
repertoire it is judged with (its row and its candidate), as a robot's real whip is not
among its simulated ones. `whip beyond` also writes each target's whole repertoire (all
its whips) to OUT/repertoire-tN.json, for `whip adapt --repertoire`.
"""
from pathlib import Path
import statistics

from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_search.campaign import read_campaign, REPERTOIRE_TRIES
from whip_search.evaluation_log import read_log
from whip_search.primitives import primitive_of
from whip_search.repertoire import LIKENESS_M, Repertoire

from . import beyond
from .cells import first_hit_median, hits_of, share, slug

REPERTOIRE_FILE = 'repertoire-t{target}.json'
SHARES = (10, 20, 30, 50)           # throws within which the tables count recoveries


def adaptation_cases():
    """(target, whip label, factors) of every whip that can reach the target."""
    models = beyond.joint_models(beyond.JOINT_MODELS)
    return [(t, label, f) for t in beyond.TARGETS for label, f in models
            if beyond.reachable(t, f)]


def adaptation_log(study, target: int, whip: str, repertoire: bool = False) -> Path:
    """Return the log of adapting a target's strike to a joint whip ('joint 7')."""
    kind = 'adapt-rep' if repertoire else 'adapt'
    return study.log_dir / f'{kind}-t{target}-{slug(whip)}.jsonl'


def run_adaptations(study, strikes: dict, repertoires: dict = None) -> None:
    """
    Adapt each target's model strike ({target: (name, Movement)}) to its whips.

    With `repertoires` ({target: Repertoire}) each case's repertoire leaves its whip out.
    """
    jobs = []
    for target, label, factors in adaptation_cases():
        repertoire = repertoires[target].without(label).as_dict() if repertoires else None
        jobs.append((target, strikes[target][1].to_json(), factors, beyond.ADAPTATION_BUDGET,
                     adaptation_log(study, target, label, bool(repertoires)), repertoire))
    kind = ' with repertoires' if repertoires else ''
    study.report(f'{len(jobs)} adaptations{kind} on {study.pool.workers} workers ...')
    study.pool.run(beyond.adaptation_job, jobs)


def build_repertoires(study, strikes: dict) -> dict:
    """{target: Repertoire} from the BOBYQA adaptations; read where written for the strike."""
    repertoires = {}
    for target, (_, movement) in strikes.items():
        path = study.out_dir / REPERTOIRE_FILE.format(target=target)
        strike = primitive_of(movement).vector(movement)
        if path.exists():
            repertoire = Repertoire.read(path)
            if repertoire.strike == [float(v) for v in strike]:
                repertoires[target] = repertoire
                continue
        repertoires[target] = _build_repertoire(study, target, movement)
        repertoires[target].write(path)
    return repertoires


def _build_repertoire(study, target: int, movement) -> Repertoire:
    """
    Every whip the strike misses, every strike adapted to one of them, thrown at the others.

    A strike hits its own whip (it was adapted to it: L* 0), so that throw is not made again.
    """
    family = primitive_of(movement)
    whips, candidates = [], []
    for case_target, label, factors in adaptation_cases():
        log = adaptation_log(study, case_target, label)
        if case_target != target:
            continue
        strike = read_log(log)[1][0]               # BOBYQA's first throw: the strike
        if strike['hit']:
            continue
        whips.append({'label': label, 'factors': factors, 'strike_l_star': strike['l_star']})
        outcome = read_campaign(log).per_target[target]
        if outcome.hit:
            candidates.append({'whip': label, 'params': [float(v) for v in outcome.params]})
    jobs = [(family.movement(c['params']).to_json(), target, w['factors'])
            for w in whips for c in candidates if c['whip'] != w['label']]
    study.report(f'repertoire of target {target}: {len(jobs)} throws on '
                 f'{study.pool.workers} workers ...')
    scores = iter(study.pool.run(beyond.perturbed_job, jobs))
    l_star = [[0.0 if c['whip'] == w['label'] else float(next(scores)[0]) for c in candidates]
              for w in whips]
    return Repertoire(target, family.name, [float(v) for v in family.vector(movement)],
                      whips, candidates, l_star)


def adaptation_section(study, strikes: dict, repertoires: dict) -> list:
    """Adapting the model's strikes to each reachable perturbed whip, in throws, two ways."""
    budget = beyond.ADAPTATION_BUDGET
    alone, first = {}, {}
    for target, label, _ in adaptation_cases():
        for throws, with_repertoire in ((alone, False), (first, True)):
            log = adaptation_log(study, target, label, with_repertoire)
            outcome = read_campaign(log).per_target[target]
            throws.setdefault(target, []).append(outcome.evaluations if outcome.hit else 0)
    sizes = ', '.join(f'T{t} {len(r.candidates)} strikes for {len(r.whips)} whips'
                      for t, r in repertoires.items())
    return [
        "## 6. Adaptation: from the model's strike to a whip that is not the model", '',
        "`whip adapt` throws the model's strike at the plant as it is and, if it misses, "
        'searches about it with BOBYQA (small steps first), the controller and optimiser '
        "keeping the model's whip. Strikes: " + ', '.join(
            f'T{t} {name}' for t, (name, _) in strikes.items()) + f'. Whips: the '
        f'{beyond.JOINT_MODELS} joint whips of section 5 that can reach the target. A case is '
        f'recovered when a throw hits within {budget}; throws to recover count the first '
        'throw (the strike as it is).', '',
        *_throws_table(alone, budget), '', adaptation_verdict(_all(alone), budget), '',
        '### With a repertoire from simulation', '',
        '`whip adapt --repertoire FILE`: before a robot throws, its model can be varied at no '
        'cost. A repertoire holds the strikes adapted (above) to the whips the model strike '
        'misses, and the L* each of them, and the strike, scores on each of those whips. '
        'After the strike misses, the next throw is the candidate that hits the simulated '
        "whips most like the real one, judged by how near their L*s lie to the throws' so "
        f'far (a Gaussian likeness {LIKENESS_M} m wide); after {REPERTOIRE_TRIES} candidates, '
        "BOBYQA about the best throw (steps as above). Each case's own whip is left out of "
        'the repertoire it is judged with. Repertoires (whole, written to '
        f'`{REPERTOIRE_FILE.format(target="N")}`): {sizes}.', '',
        *_throws_table(first, budget), '', adaptation_verdict(_all(first), budget), '']


def _all(throws: dict) -> list:
    return [n for values in throws.values() for n in values]


def _throws_table(throws: dict, budget: int) -> list:
    """Rows per target and for all: cases, recovered, median throws, shares within SHARES."""
    lines = ['| target | reachable whips | recovered | median throws | ' + ' | '.join(
        f'within {n}' for n in SHARES) + ' |', '|---' * (4 + len(SHARES)) + '|']
    rows = [(str(t), throws.get(t, [])) for t in beyond.TARGETS] + [('all', _all(throws))]
    for name, values in rows:
        lines.append(f'| {name} | {len(values)} | {hits_of(values)} | '
                     f'{first_hit_median(values, budget)} | ' + ' | '.join(
                         share(values, n) for n in SHARES) + ' |')
    return lines


def adaptation_verdict(throws, budget: int) -> str:
    """Judge an adaptation against its aims from its rows: throws per case (0: missed)."""
    median = statistics.median(n if n else float('inf') for n in throws)
    within_30 = sum(1 for n in throws if n and n <= 30) / len(throws)
    return (f'Against the aims (a median of at most 10 throws, at least 90% within 30): '
            f'median {first_hit_median(throws, budget)} '
            f'({"met" if median <= 10 else "not met"}), {within_30:.0%} within 30 '
            f'({"met" if within_30 >= 0.9 else "not met"}).')


def model_strikes(target6) -> dict:
    """
    {target: (name, Movement)}: the model's strikes adaptation starts from.

    Table 1's for targets 1-5 and the stored target-6 hit (Table 1's target 6 misses).
    """
    strikes = {t: ('Table 1', Movement.from_params(TABLE1[t])) for t in beyond.TARGETS
               if t != 6}
    if target6 is not None:
        strikes[6] = (beyond.MOVEMENT_FILE, target6[1])
    return strikes
