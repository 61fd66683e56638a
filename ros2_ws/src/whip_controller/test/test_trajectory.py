import math

import pytest
from whip_common.movement import Movement
from whip_controller.trajectory import minimum_jerk

MOVE = Movement((-1.0, 0.5, 0.2, 1.4), (1.7, -1.0, 0.3, 0.4), 0.6)


def test_starts_and_ends_at_rest_on_the_postures():
    q0, dq0 = minimum_jerk(MOVE, 0.0)
    assert q0 == list(MOVE.initial) and dq0 == [0.0] * 4
    q0, dq0 = minimum_jerk(MOVE, MOVE.duration)
    assert q0 == pytest.approx(MOVE.final, abs=1e-15) and dq0 == [0.0] * 4


def test_midpoint_is_halfway_at_peak_speed():
    q0, dq0 = minimum_jerk(MOVE, MOVE.duration / 2)
    for a, b, q, v in zip(MOVE.initial, MOVE.final, q0, dq0):
        assert q == pytest.approx((a + b) / 2, abs=1e-12)
        assert v == pytest.approx(1.875 * (b - a) / MOVE.duration, rel=1e-12)


def test_velocity_is_the_derivative_of_position():
    h = 1e-6
    for t in (0.05, 0.2, 0.37, 0.55):
        ahead, _ = minimum_jerk(MOVE, t + h)
        behind, _ = minimum_jerk(MOVE, t - h)
        _, dq0 = minimum_jerk(MOVE, t)
        for a, b, v in zip(ahead, behind, dq0):
            assert (a - b) / (2 * h) == pytest.approx(v, rel=1e-6, abs=1e-9)


def test_holds_the_final_posture_after_the_movement():
    q0, dq0 = minimum_jerk(MOVE, 2.0)
    assert q0 == list(MOVE.final) and dq0 == [0.0] * 4


@pytest.mark.parametrize('params, reason', [
    ([0.0] * 8, '9 parameters'),
    ([0.0] * 8 + [math.nan], 'finite'),
    ([0.0] * 8 + [0.0], 'positive'),
    ([0.0] * 8 + [-0.5], 'positive'),
])
def test_malformed_movements_are_refused_with_a_reason(params, reason):
    with pytest.raises(ValueError, match=reason):
        Movement.from_params(params)
