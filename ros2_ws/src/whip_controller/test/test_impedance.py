import numpy as np
import pytest
from whip_common.movement import Movement
from whip_controller.arm_model import ArmModel
from whip_controller.impedance import ImpedanceController
from whip_controller.trajectory import minimum_jerk

# The paper's Kq (the symmetric part of a measured arm stiffness), N m / rad.
PAPER_KQ = np.array([[17.4, 6.85, -7.75, 8.40], [6.85, 33.0, 3.70, 0.0],
                     [-7.75, 3.70, 27.7, 0.0], [8.40, 0.0, 0.0, 23.2]])
MOVE = Movement((-0.9, 1.0, 0.0, 1.4), (1.7, -1.0, 0.0, 1.4), 0.58)


def test_damping_defaults_to_five_percent_of_stiffness():
    controller = ImpedanceController()
    # The paper: Bq = 0.05 Kq (its numbers, not the code's own constants, which this checks).
    assert np.array_equal(controller.stiffness, PAPER_KQ)
    assert np.allclose(controller.damping, 0.05 * PAPER_KQ, rtol=0, atol=1e-15)


def test_law_is_stiffness_damping_and_gravity():
    controller = ImpedanceController()
    controller.set_movement(MOVE)
    rng = np.random.default_rng(1)
    K, B = np.array(controller.stiffness), np.array(controller.damping)
    for t in (0.0, 0.1, 0.3, 1.0):
        q, dq = rng.uniform(-1, 1, 4), rng.uniform(-3, 3, 4)
        q0, dq0 = map(np.array, minimum_jerk(MOVE, t))
        expected = K @ (q0 - q) + B @ (dq0 - dq) + ArmModel().gravity_torque(q)
        assert controller.torque(t, q.tolist(), dq.tolist()) == pytest.approx(expected, abs=1e-12)


def test_torque_vanishes_without_gravity_on_the_trajectory():
    controller = ImpedanceController(arm=ArmModel(gravity=0.0))
    controller.set_movement(MOVE)
    q0, dq0 = minimum_jerk(MOVE, 0.2)
    assert controller.torque(0.2, q0, dq0) == pytest.approx([0.0] * 4, abs=1e-12)


def test_rejects_a_matrix_of_the_wrong_shape():
    with pytest.raises(ValueError, match='4x4'):
        ImpedanceController(stiffness=[[1.0, 0.0], [0.0, 1.0]])
