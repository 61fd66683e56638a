"""The optimiser table, and CMA-ES and CRS2-LM beside DIRECT-L: seeds, stops, budgets, batches."""
import json
import math
from pathlib import Path

import pytest
from whip_search.evaluation_log import read_log
from whip_search.pool import in_process_episodes
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
from whip_search.search import optimise, OPTIMISERS
from whip_search.target_search import SearchSpec, TargetSearch


def local_search(target, budget, log_path, control_period=None, spec=SearchSpec(),
                 workers: int = 1, should_stop=None, resume: bool = False):
    """Search in-process (over `workers` episode processes)."""
    with in_process_episodes(control_period, workers) as episodes:
        return TargetSearch(target=target, episodes=episodes, budget=budget, spec=spec,
                            log_path=log_path, resume=resume).run(should_stop=should_stop)


CENTRE = [lo + 0.3 * (hi - lo) for lo, hi in zip(LOWER_BOUNDS, UPPER_BOUNDS)]


def bowl(params):
    """Return a smooth objective whose L* is 0 (a hit) within 0.15 of CENTRE (scaled units)."""
    distance = math.sqrt(sum(((p - c) / (hi - lo)) ** 2 for p, c, lo, hi in
                             zip(params, CENTRE, LOWER_BOUNDS, UPPER_BOUNDS)))
    return (0.0, True) if distance < 0.15 else (distance, False)


def run(optimiser, seed, budget=3000, **options):
    seen = []
    result = optimise(bowl, optimiser, seed, max_evaluations=budget,
                      on_evaluation=seen.append, **options)
    return result, seen


@pytest.mark.parametrize('optimiser', list(OPTIMISERS))
def test_every_optimiser_of_the_table_runs_a_10_evaluation_search_into_its_log(optimiser,
                                                                               tmp_path):
    spec = SearchSpec(optimiser, seed=2).check()
    result = local_search(3, 10, tmp_path / 'log.jsonl', control_period=1e-3, spec=spec)
    settings, records = read_log(tmp_path / 'log.jsonl')
    assert result.evaluations == len(records) == 10 and not result.hit
    assert settings['optimiser'] == OPTIMISERS[optimiser].library
    assert ('seed' in settings) == OPTIMISERS[optimiser].stochastic
    assert result.l_star == min(r['l_star'] for r in records)


def test_the_optimise_goals_point_at_the_table_and_every_name_in_it_is_taken():
    msgs = Path(__file__).resolve().parents[2] / 'whip_msgs'
    for path in (msgs / 'action' / 'Optimise.action', msgs / 'srv' / 'Optimise.srv'):
        (line,) = [line for line in path.read_text().splitlines()
                   if line.startswith('string optimiser ')]
        assert 'whip_search.search.OPTIMISERS' in line, (path.name, line)
    for name in OPTIMISERS:
        assert SearchSpec(name).check().optimiser == name


@pytest.mark.parametrize('optimiser', [n for n, o in OPTIMISERS.items() if o.stochastic])
def test_a_seed_gives_one_sequence_and_other_seeds_others(optimiser):
    first, seen_first = run(optimiser, 3, budget=60)
    again, seen_again = run(optimiser, 3, budget=60)
    other, seen_other = run(optimiser, 4, budget=60)
    assert [e.params for e in seen_first] == [e.params for e in seen_again]
    assert [e.params for e in seen_first] != [e.params for e in seen_other]
    assert all(lo <= p <= hi for e in seen_first
               for p, lo, hi in zip(e.params, LOWER_BOUNDS, UPPER_BOUNDS))


@pytest.mark.parametrize('optimiser', ['cma-es', 'crs2-lm'])
def test_the_search_stops_at_the_first_hit(optimiser):
    result, seen = run(optimiser, 1)
    assert result.hit and result.l_star == 0.0
    assert seen[-1].hit and not any(e.hit for e in seen[:-1])
    assert result.evaluations == len(seen) < 3000


@pytest.mark.parametrize('optimiser', ['direct-l', 'cma-es', 'crs2-lm'])
@pytest.mark.parametrize('budget', [1, 7, 23])
def test_the_budget_is_exact(optimiser, budget):
    never = lambda params: (1.0 + sum(params) ** 2, False)  # noqa: E731
    seen = []
    result = optimise(never, optimiser, 2, max_evaluations=budget, on_evaluation=seen.append)
    assert result.evaluations == len(seen) == budget and not result.hit


def test_a_parallel_generation_gives_the_serial_run_and_stops_at_its_first_hit():
    serial, seen_serial = run('cma-es', 5)
    batches = []

    def batch(points):
        batches.append(len(points))
        return [bowl(p) for p in points]

    parallel, seen_parallel = run('cma-es', 5, evaluate_batch=batch)
    assert [(e.params, e.l_star) for e in seen_parallel] == \
        [(e.params, e.l_star) for e in seen_serial]
    assert parallel.evaluations == serial.evaluations and parallel.hit
    assert set(batches[:-1]) == {10}           # 4 + 3 ln 9 points a generation, for 9 numbers


def test_a_stop_request_ends_cma_es_with_the_best_so_far():
    calls = []
    result = optimise(lambda p: (calls.append(p) or 1.0, False), 'cma-es', 1,
                      should_stop=lambda: len(calls) >= 12)
    assert result.stopped and result.evaluations == 12


def test_unknown_optimisers_primitives_and_seeds_are_refused():
    for spec, reason in ((SearchSpec('nelder-mead'), 'unknown optimiser'),
                         (SearchSpec(primitive='quadruple'), 'unknown primitive'),
                         (SearchSpec('cma-es', 0), 'seed')):
        with pytest.raises(ValueError, match=reason):
            spec.check()


def test_cma_es_over_two_episode_workers_equals_the_serial_search(tmp_path):
    """Real episodes: one CMA-ES generation and a bit, serial and over a worker pool."""
    spec = SearchSpec('cma-es', 2, 'double')
    serial = local_search(6, 14, tmp_path / 'serial.jsonl', control_period=1e-3, spec=spec)
    pooled = local_search(6, 14, tmp_path / 'pooled.jsonl', control_period=1e-3, spec=spec,
                          workers=2)
    logs = [[json.loads(line) for line in (tmp_path / name).read_text().splitlines()]
            for name in ('serial.jsonl', 'pooled.jsonl')]
    assert logs[0][0] == logs[1][0] and logs[0][0]['settings']['primitive'] == 'double'
    assert logs[0][0]['settings']['seed'] == 2
    strip = [[(r['params'], r['l_star'], r['hit']) for r in log[1:]] for log in logs]
    assert strip[0] == strip[1] and len(strip[0]) == 14 and len(strip[0][0][0]) == 15
    assert (serial.params, serial.l_star) == (pooled.params, pooled.l_star)


def test_an_interrupted_cma_es_search_resumes_to_the_uninterrupted_result(tmp_path):
    spec = SearchSpec('cma-es', 3)
    whole = local_search(2, 12, tmp_path / 'whole.jsonl', control_period=1e-3, spec=spec)
    calls = []
    cut = local_search(2, 12, tmp_path / 'cut.jsonl', control_period=1e-3, spec=spec,
                       should_stop=lambda: calls.append(1) or len(calls) > 5)
    assert cut.stopped and cut.evaluations == 5
    resumed = local_search(2, 12, tmp_path / 'cut.jsonl', control_period=1e-3, spec=spec,
                           resume=True)
    assert resumed.replayed == 5 and resumed.evaluations == whole.evaluations
    assert (resumed.params, resumed.l_star) == (whole.params, whole.l_star)


@pytest.mark.parametrize('room', [0.0, 0.3, 0.9, 1.5])      # in steps from the bound
def test_bobyqa_throws_its_start_first_even_within_a_step_of_a_bound(room):
    step = 0.02
    start = [(lo + hi) / 2 for lo, hi in zip(LOWER_BOUNDS, UPPER_BOUNDS)]
    start[0] = LOWER_BOUNDS[0] + room * step * (UPPER_BOUNDS[0] - LOWER_BOUNDS[0])
    start[7] = UPPER_BOUNDS[7] - room * step * (UPPER_BOUNDS[7] - LOWER_BOUNDS[7])
    asked = []

    def evaluate(params):
        asked.append(params)
        return 1.0 + sum((a - b) ** 2 for a, b in zip(params, start)), False
    optimise(evaluate, 'bobyqa', start=start, step=step, max_evaluations=3)
    assert asked[0] == pytest.approx(start, abs=1e-15)
