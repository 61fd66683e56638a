"""L* on constructed geometry: arm at zero angles, whip hanging straight down the -z axis."""
import math

import pytest
from whip_common.targets import target_position
from whip_common.timing import step_count
from whip_search.episode_result import l_star
from whip_sim.plant import WhipPlant

TIP_Z = -(0.294 + 0.291 + 25 * 0.072)


def approach_at_rest(target):
    plant = WhipPlant()
    plant.reset([0.0] * 4, target)
    sensor = plant.start_sensing(1)
    sensor.sample()
    return sensor.approach()


def test_miss_scores_the_centre_distance():
    approach = approach_at_rest((0.3, 0.0, TIP_Z))
    assert approach.distance == pytest.approx(0.3, abs=1e-12)
    assert (approach.node, approach.hit, approach.time) == (25, False, 0.0)
    assert l_star(approach.hit, approach.distance) == approach.distance


def test_hit_at_centre_distance_up_to_the_sum_of_radii():
    approach = approach_at_rest((0.0499, 0.0, TIP_Z))
    assert approach.hit and l_star(approach.hit, approach.distance) == 0.0
    assert not approach_at_rest((0.0501, 0.0, TIP_Z)).hit


def test_only_the_last_fifteen_nodes_are_scored():
    node_5 = -(0.585 + 5 * 0.072)
    node_11 = -(0.585 + 11 * 0.072)
    approach = approach_at_rest((0.0, 0.0, node_5))
    assert approach.node == 11
    assert approach.distance == pytest.approx(node_5 - node_11, abs=1e-12)
    assert not approach.hit


def test_episode_length_is_that_of_the_study():
    assert step_count(2.1, 1e-4) == 21001


def test_study_targets():
    assert target_position(1) == pytest.approx((1.995, 0.0, 0.0))
    assert target_position(5) == pytest.approx((1.68644, 1.68644, 0.0), abs=1e-5)
    assert target_position(6) == pytest.approx((1.19250, 1.19250, 1.68644), abs=1e-5)
    for bad in (0, 7, (1.0, 2.0), (1.0, math.inf, 0.0)):
        with pytest.raises(ValueError):
            target_position(bad)
