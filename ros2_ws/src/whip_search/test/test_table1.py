"""Each row of the paper's Table 1, evaluated as one in-process episode."""
import pytest
from whip_common.movement import Movement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_search.episode import EpisodeRunner


@pytest.fixture(scope='module')
def runner():
    return EpisodeRunner()


@pytest.mark.parametrize('target', [1, 2, 3, 4, 5])
def test_rows_1_to_5_hit(runner, target):
    result = runner.run(Movement.from_params(TABLE1[target]), target_position(target))
    assert result.hit and result.l_star == 0.0 and not result.unstable
    assert result.steps < 21001          # a hit ends the episode at once


def test_row_6_misses_by_a_tenth_of_a_metre(runner):
    result = runner.run(Movement.from_params(TABLE1[6]), target_position(6))
    assert not result.hit and result.steps == 21001
    assert round(result.l_star, 3) == 0.102
    assert result.closest_node == 25


def test_instability_guard_stops_a_violent_movement(runner):
    violent = Movement((-1.5, -1.5, -1.5, 0.0), (3.1, 1.5, 1.5, 2.8), 0.01)
    result = runner.run(violent, target_position(1))
    assert result.unstable and not result.hit and result.steps < 1000
    assert result.l_star > 0.05


def test_coarser_control_period_holds_torque_between_commands():
    coarse = EpisodeRunner(control_period=1e-3)
    result = coarse.run(Movement.from_params(TABLE1[3]), target_position(3))
    assert result.hit
    with pytest.raises(ValueError, match='multiple'):
        EpisodeRunner(control_period=1.5e-4)
