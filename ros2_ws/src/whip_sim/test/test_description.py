"""The robot description (whip_description's URDF) against the plant's MuJoCo model."""
import math
import random
import xml.etree.ElementTree as ElementTree

import mujoco
import numpy as np
import pytest
from whip_common.study import JOINT_NAMES
from whip_description.urdf import build_urdf
from whip_sim.plant import WhipPlant


def rotation(axis, angle):
    """Rodrigues' rotation about a unit axis."""
    x, y, z = axis / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k


def link_positions(robot, angles: dict) -> dict:
    """World positions of every link frame, walking the joint tree from the root."""
    joints = {j.find('child').get('link'): j for j in robot.findall('joint')}
    frames = {}

    def frame(link):
        if link not in frames:
            joint = joints.get(link)
            if joint is None:
                frames[link] = (np.eye(3), np.zeros(3))
            else:
                rot, pos = frame(joint.find('parent').get('link'))
                offset = np.array([float(v) for v in joint.find('origin').get('xyz').split()])
                pos = pos + rot @ offset
                if joint.get('type') != 'fixed':
                    axis = np.array([float(v) for v in joint.find('axis').get('xyz').split()])
                    rot = rot @ rotation(axis, angles[joint.get('name')])
                frames[link] = (rot, pos)
        return frames[link]
    return {link.get('name'): frame(link.get('name'))[1] for link in robot.findall('link')}


@pytest.mark.parametrize('seed', range(5))
def test_forward_kinematics_equals_the_mujoco_model_at_random_angles(seed):
    robot = ElementTree.fromstring(build_urdf())
    plant = WhipPlant()
    rng = random.Random(seed)
    q = [rng.uniform(-math.pi, math.pi) for _ in JOINT_NAMES]
    plant.data.qpos[:len(q)] = q
    mujoco.mj_kinematics(plant.model, plant.data)
    positions = link_positions(robot, dict(zip(JOINT_NAMES, q)))
    assert np.allclose(positions['hand'], plant.hand_position(), atol=1e-12)
    assert np.allclose(positions['forearm'], plant.elbow_position(), atol=1e-12)


def test_masses_centres_and_inertias_are_the_models():
    robot = ElementTree.fromstring(build_urdf())
    plant = WhipPlant()
    for name in ('upper_arm', 'forearm'):
        inertial = robot.find(f"link[@name='{name}']/inertial")
        body = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_BODY, name)
        assert float(inertial.find('mass').get('value')) == plant.model.body_mass[body]
        com = [float(v) for v in inertial.find('origin').get('xyz').split()]
        assert np.allclose(com, plant.model.body_ipos[body])
        tensor = inertial.find('inertia')
        diagonal = [float(tensor.get(k)) for k in ('ixx', 'iyy', 'izz')]
        assert np.allclose(diagonal, plant.model.body_inertia[body])
