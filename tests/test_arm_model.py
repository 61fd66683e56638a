"""The controller's own arm model against MuJoCo's kinematics of the plant."""
import mujoco
import numpy as np
import pytest
from whip_common.movement import Movement
from whip_controller.arm_model import ArmModel
from whip_controller.impedance import ImpedanceController
from whip_sim.plant import WhipPlant

POSTURES = [(0.0, 0.0, 0.0, 0.0), (-0.9, 1.0, 0.3, 1.2), (-1.2, -0.5, 0.6, 0.4),
            (-0.5, 0.2, -1.0, 2.0), (-1.4, 1.5, 1.5, 2.7)]


def mujoco_gravity_torque(plant, q):
    """sum_p J_p^T (-m g), arm joints only: both segment COMs and the whip lumped at the hand."""
    m, d = plant.model, plant.data
    d.qpos[:] = 0.0
    d.qpos[:4] = q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    torque = np.zeros(4)
    jac = np.zeros((3, m.nv))
    points = [(d.xipos[m.body('upper_arm').id], 1.595, m.body('upper_arm').id),
              (d.xipos[m.body('forearm').id], 0.869, m.body('forearm').id),
              (d.site_xpos[m.site('hand').id], 0.3, m.body('forearm').id)]
    for point, mass, body in points:
        mujoco.mj_jac(m, d, jac, None, point, body)
        torque += jac[:, :4].T @ (mass * 9.81 * np.array([0.0, 0.0, 1.0]))
    return torque


@pytest.mark.parametrize('q', POSTURES)
def test_gravity_torque_matches_mujoco_jacobians(q):
    expected = mujoco_gravity_torque(WhipPlant(), q)
    assert ArmModel().gravity_torque(q) == pytest.approx(expected, abs=1e-12)


@pytest.mark.parametrize('q', POSTURES)
def test_hand_position_matches_mujoco(q):
    plant = WhipPlant()
    plant.reset(q, (1.0, 0.0, 0.0))
    assert ArmModel().hand_position(q) == pytest.approx(plant.hand_position(), abs=1e-12)


def held_drift(q, controller, seconds=0.5):
    """Largest joint drift after holding posture q (whip hanging) under `controller`."""
    plant = WhipPlant()
    controller.set_movement(Movement(q, q, 1.0))
    plant.reset(q, (5.0, 5.0, 5.0))
    steps = int(seconds / plant.timestep)
    plant.start_sensing(steps)
    for k in range(steps):
        angles, rates = plant.joint_state()
        plant.step(controller.torque(k * plant.timestep, angles, rates))
    return np.abs(np.array(plant.joint_state()[0]) - q).max()


@pytest.mark.parametrize('q', POSTURES[1:4])
def test_compensation_holds_the_arm_still_with_the_whip_hanging(q):
    """
    Half a second at a held posture: the arm does not sag.

    The whip's weight at the hand is compensated exactly (an uncompensated 0.3 kg would sag
    it by ~0.05 rad).
    """
    assert held_drift(q, ImpedanceController()) < 1e-9


def test_without_the_payload_term_the_arm_sags():
    """Return the check above can fail: leave out the whip's mass and the arm drifts."""
    assert held_drift(POSTURES[1], ImpedanceController(arm=ArmModel(payload_mass=0.0))) > 1e-3
