"""Richer movements: overlapping submovements and a time-varying stiffness (no ROS)."""
import json
from pathlib import Path
import struct
import zlib

import numpy as np
import pytest
from whip_common.movement import Movement, Submovement
from whip_common.study import TABLE1
from whip_common.targets import target_position
from whip_controller.impedance import ImpedanceController
from whip_controller.trajectory import minimum_jerk, stiffness_scale
from whip_search.episode import EpisodeRunner
from whip_search.primitives import primitive, PRIMITIVES

BEYOND_MOVEMENT = Path(__file__).parents[1] / 'docs' / 'beyond' / 'target6-movement.json'
ROW3 = Movement.from_params(TABLE1[3])
LATER = Submovement((1.2, -0.5, 0.3, 0.9), 0.4, 0.3)


def paper_minimum_jerk(start, goal, duration, t):
    """Flash and Hogan's closed form, written out independently of the code."""
    tau = np.clip(t / duration, 0.0, 1.0)
    shape = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    return np.asarray(start) + (np.asarray(goal) - start) * shape


def test_the_study_movement_is_unchanged_by_the_extensions():
    params = list(TABLE1[3])
    movement = primitive('single').movement(params)
    assert movement == Movement.from_params(params) and movement.is_single
    assert movement.end == movement.duration
    # The 32-bit id the plant checks is the CRC of the 9 parameters, as before.
    assert movement.movement_id == zlib.crc32(struct.pack('<9d', *params))


@pytest.mark.parametrize('t', [0.0, 0.1, 0.35, 0.5, 0.62, 0.7, 0.9, 1.5])
def test_a_later_submovement_adds_its_minimum_jerk_step(t):
    movement = Movement(ROW3.initial, ROW3.final, ROW3.duration, (LATER,))
    q0, _ = minimum_jerk(movement, t)
    expected = (paper_minimum_jerk(ROW3.initial, ROW3.final, ROW3.duration, t)
                + paper_minimum_jerk(ROW3.final, LATER.target, LATER.duration, t - LATER.onset)
                - np.asarray(ROW3.final))
    assert q0 == pytest.approx(expected, abs=1e-12)


def test_the_virtual_trajectory_ends_at_the_last_target_and_rests():
    second = Submovement((0.5, 0.1, 0.0, 1.0), 0.5, 0.9)
    movement = Movement(ROW3.initial, ROW3.final, ROW3.duration, (LATER, second))
    assert movement.end == pytest.approx(1.4)
    q0, dq0 = minimum_jerk(movement, 1.4)
    assert q0 == pytest.approx(second.target, abs=1e-12) and dq0 == [0.0] * 4


def test_the_stiffness_scale_is_linear_between_evenly_spaced_values():
    movement = Movement(ROW3.initial, ROW3.final, 0.6, (), (1.0, 3.0, 0.5))
    assert stiffness_scale(movement, 0.0) == 1.0
    assert stiffness_scale(movement, 0.15) == pytest.approx(2.0)
    assert stiffness_scale(movement, 0.3) == pytest.approx(3.0)
    assert stiffness_scale(movement, 0.45) == pytest.approx(1.75)
    assert stiffness_scale(movement, 2.0) == 0.5
    assert stiffness_scale(ROW3, 0.3) == 1.0


def test_a_scaled_stiffness_scales_the_impedance_and_keeps_the_damping_ratio():
    controller = ImpedanceController()
    controller.set_movement(Movement(ROW3.initial, ROW3.final, ROW3.duration, (), (2.0, 2.0)))
    q, dq = [0.1, 0.2, -0.1, 1.0], [0.5, -0.3, 0.2, 0.1]
    q0, dq0 = minimum_jerk(ROW3, 0.2)
    kq, bq = np.array(controller.stiffness), np.array(controller.damping)
    gravity = np.array(controller.arm.gravity_torque(q))
    expected = 2.0 * (kq @ (np.subtract(q0, q)) + bq @ (np.subtract(dq0, dq))) + gravity
    assert controller.torque(0.2, q, dq) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert np.allclose(bq, 0.05 * kq)


def test_a_unit_stiffness_scale_gives_the_study_episode_bit_for_bit():
    runner, xyz = EpisodeRunner(control_period=1e-3), target_position(3)
    scaled = Movement(ROW3.initial, ROW3.final, ROW3.duration, (), (1.0, 1.0, 1.0))
    study = runner.run(ROW3, xyz).as_dict()
    with_scale = runner.run(scaled, xyz).as_dict()
    study.pop('wall_s'), with_scale.pop('wall_s')
    assert with_scale == study and study['hit']


@pytest.mark.parametrize('name', list(PRIMITIVES))
def test_every_primitive_maps_its_bounds_midpoint_to_a_valid_movement(name):
    family = primitive(name)
    assert len(family.lower) == len(family.upper) == len(family.names) == family.size
    middle = [(lo + hi) / 2 for lo, hi in zip(family.lower, family.upper)]
    movement = family.movement(middle)
    assert len(movement.later) == family.submovements - 1
    assert movement.stiffness_scale == ((1.0,) * family.scale_knots)   # log2 0: the study's
    assert Movement.from_json(json.loads(json.dumps(movement.to_json()))) == movement


@pytest.mark.parametrize('data, reason', [
    ({'initial': [0] * 4, 'final': [0] * 4}, 'malformed'),
    ({'initial': [0] * 4, 'final': [0] * 4, 'duration': 0.5, 'stiffness_scale': [5, 1]},
     'stability guard'),
    ({'initial': [0] * 4, 'final': [0] * 4, 'duration': 0.5, 'stiffness_scale': [1]},
     'at least 2'),
    ({'initial': [0] * 4, 'final': [0] * 4, 'duration': 0.5,
      'submovements': [{'target': [0] * 3, 'duration': 0.5, 'onset': 0.1}]}, '4 joint angles'),
    ({'initial': [0] * 4, 'final': [0] * 4, 'duration': 0.5,
      'submovements': [{'target': [0] * 4, 'duration': 0.5, 'onset': -1}]}, 'onset'),
    ({'initial': [0] * 4, 'final': [0] * 4, 'duration': 0.5, 'speed': 2}, 'unknown'),
])
def test_malformed_movements_are_refused_with_the_reason(data, reason):
    with pytest.raises(ValueError, match=reason):
        Movement.from_json(data)


def test_a_vector_of_the_wrong_length_is_refused():
    with pytest.raises(ValueError, match='15 parameters'):
        primitive('double').movement([0.0] * 9)
    with pytest.raises(ValueError, match='unknown primitive'):
        primitive('quadruple')


def test_the_stored_target6_movement_hits_in_process(capsys):
    from whip_tools.cli import main
    assert main(['episode', '--target', '6', '--movement', str(BEYOND_MOVEMENT), '--json']) == 0
    result = json.loads(capsys.readouterr().out.splitlines()[-1])
    assert result['l_star'] == 0.0 and result['hit']
