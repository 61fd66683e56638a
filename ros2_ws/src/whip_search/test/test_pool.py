"""The one pool: results in order whatever runs them, a stop honoured, a dead worker named."""
from concurrent.futures.process import BrokenProcessPool
import os

import pytest
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_search.episode import EpisodeRunner
from whip_search.pool import Pool, run_episode, runner_options


@pytest.mark.parametrize('workers', [1, 2])
def test_a_stop_ends_the_results_at_once_and_the_pool_serves_the_next_batch(workers):
    results = []
    with Pool(workers) as pool:
        for value in pool.stream(abs, [-1, -2, -3, -4, -5],
                                 should_stop=lambda: len(results) >= 2):
            results.append(value)
        assert results == [1, 2]            # none yielded after the stop
        assert pool.run(abs, [-6, -7]) == [6, 7]


def test_a_worker_that_dies_fails_the_batch_instead_of_hanging():
    with Pool(2) as pool:
        with pytest.raises(BrokenProcessPool):
            pool.run(os._exit, [3, 3])


def test_episodes_on_two_workers_are_the_serial_ones():
    options = runner_options(control_period=1e-3)
    jobs = [(options, TABLE1[t], target_position(t)) for t in (1, 3, 6)]
    with Pool(2) as pool:
        pooled = pool.run(run_episode, jobs)
    runner = EpisodeRunner(control_period=1e-3)
    serial = [runner.run(Movement.from_params(params), xyz) for _, params, xyz in jobs]
    untimed = lambda r: {k: v for k, v in r.as_dict().items() if k != 'wall_s'}  # noqa: E731
    assert [untimed(r) for r in pooled] == [untimed(r) for r in serial]
