import mujoco
import numpy as np
import pytest
from whip_common.study import JOINT_NAMES
from whip_sim.model import load_model, ModelParams, WhipParams
from whip_sim.plant import WhipPlant


@pytest.fixture(scope='module')
def model():
    return load_model()


def test_degrees_of_freedom(model):
    assert (model.nq, model.nv, model.nu) == (54, 54, 4)
    assert [model.joint(i).name for i in range(4)] == list(JOINT_NAMES)


def test_simulation_settings(model):
    assert model.opt.timestep == 1e-4
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    assert model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert tuple(model.opt.gravity) == (0.0, 0.0, -9.81)


def test_masses(model):
    body = {model.body(i).name: model.body_mass[i] for i in range(model.nbody)}
    assert body['upper_arm'] == 1.595 and body['forearm'] == 0.869
    whip = [body[f'whip_node_{i}'] for i in range(1, 26)]
    assert whip == [0.012] * 25 and sum(whip) == pytest.approx(0.3, abs=1e-12)
    # Sphere inertia 2/5 m r^2 from the geom, cylinders massless.
    sphere = [0.4 * 0.012 * 0.02 ** 2] * 3
    assert model.body_inertia[model.body('whip_node_7').id] == pytest.approx(sphere)


def test_whip_joints(model):
    stiffness = {model.joint(i).name: model.jnt_stiffness[i] for i in range(model.njnt)}
    damping = {model.joint(i).name: model.dof_damping[model.jnt_dofadr[i]]
               for i in range(model.njnt)}
    assert stiffness['whip_node_1_x'] == stiffness['whip_node_1_y'] == 0.0
    assert damping['whip_node_1_x'] == damping['whip_node_1_y'] == 0.0
    for i in range(2, 26):
        for axis in 'xy':
            assert stiffness[f'whip_node_{i}_{axis}'] == 0.242
            assert damping[f'whip_node_{i}_{axis}'] == 0.092
    assert all(model.dof_damping[:4] == 0.0) and all(model.dof_armature == 0.0)


def test_lengths_hanging_straight_down():
    plant = WhipPlant()
    plant.reset([0.0] * 4, (1.0, 0.0, 0.0))
    assert plant.hand_position() == pytest.approx([0.0, 0.0, -0.585], abs=1e-12)
    nodes = plant.node_positions()
    expected_z = -0.585 - 0.072 * np.arange(1, 26)
    assert nodes[:, 2] == pytest.approx(expected_z, abs=1e-12)
    assert np.abs(nodes[:, :2]).max() < 1e-12


def test_whip_hangs_down_whatever_the_arm_posture():
    plant = WhipPlant()
    plant.reset([-0.9, 1.0, 0.3, 1.2], (1.0, 0.0, 0.0))
    nodes = plant.node_positions()
    links = np.diff(np.vstack([plant.hand_position(), nodes]), axis=0)
    assert links == pytest.approx(np.tile([0.0, 0.0, -0.072], (25, 1)), abs=1e-12)


def test_parameters_are_overridable():
    model = load_model(ModelParams(whip=WhipParams(nodes=10), timestep=5e-4))
    assert model.nv == 4 + 20 and model.opt.timestep == 5e-4
