"""
The controller's own kinematic model of the 4-DOF arm (no simulator inside).

Joint order and axes as in the study: J1 flexion about -y, J2 adduction about -x,
J3 rotation about z (composed in that order at the shoulder), J4 elbow about -y.
At zero angles the arm hangs along -z.
"""
from dataclasses import dataclass
import math

import numpy as np
from whip_common import study


@dataclass(frozen=True)
class ArmModel(study.ArmSegments):
    """What the controller believes of the arm: segments, masses and the payload at the hand."""

    payload_mass: float = study.WHIP_MASS      # the whip's mass, lumped at the hand
    gravity: float = study.GRAVITY

    def gravity_torque(self, q):
        """
        Joint torques that cancel gravity on the arm and the payload: dU/dq.

        U = g * z-coordinates weighted by mass; the closed form follows from
        z = e_z^T Ry(-q1) Rx(-q2) Rz(q3) w(q4), w being the mass-weighted segment
        offsets in the upper-arm frame.
        """
        s1, c1 = math.sin(q[0]), math.cos(q[0])
        s2, c2 = math.sin(q[1]), math.cos(q[1])
        s3, c3 = math.sin(q[2]), math.cos(q[2])
        s4, c4 = math.sin(q[3]), math.cos(q[3])
        g = self.gravity
        a = g * (self.upper_arm_mass * self.upper_arm_com
                 + (self.forearm_mass + self.payload_mass) * self.upper_arm_length)
        b = g * (self.forearm_mass * self.forearm_com + self.payload_mass * self.forearm_length)
        bs4 = b * s4
        reach = a + b * c4
        return [
            (c1 * c3 + s1 * s2 * s3) * bs4 + s1 * c2 * reach,
            -c1 * c2 * s3 * bs4 + c1 * s2 * reach,
            -(s1 * s3 + c1 * s2 * c3) * bs4,
            (s1 * c3 - c1 * s2 * s3) * b * c4 + c1 * c2 * bs4,
        ]

    def shoulder_rotation(self, q) -> np.ndarray:
        """Rotation of the upper arm for joint angles q."""
        return _rot_y(-q[0]) @ _rot_x(-q[1]) @ _rot_z(q[2])

    def elbow_position(self, q) -> np.ndarray:
        """Return the elbow's position for joint angles q."""
        return self.shoulder_rotation(q) @ np.array([0.0, 0.0, -self.upper_arm_length])

    def hand_position(self, q) -> np.ndarray:
        """Return the hand's position for joint angles q."""
        forearm = _rot_y(-q[3]) @ np.array([0.0, 0.0, -self.forearm_length])
        return self.shoulder_rotation(q) @ (np.array([0.0, 0.0, -self.upper_arm_length]) + forearm)

    def hand_jacobian(self, q, eps: float = 1e-7) -> np.ndarray:
        """3x4 translational Jacobian of the hand, by central differences."""
        q = np.asarray(q, dtype=float)
        columns = []
        for j in range(study.N_JOINTS):
            dq = np.zeros(study.N_JOINTS)
            dq[j] = eps
            columns.append((self.hand_position(q + dq) - self.hand_position(q - dq)) / (2 * eps))
        return np.column_stack(columns)


def _rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
