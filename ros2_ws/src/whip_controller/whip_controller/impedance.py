"""
Joint impedance about a virtual trajectory, with gravity compensation.

tau = Kq (q0 - q) + Bq (dq0 - dq) + tau_G(q), computed from measured joint angles and
rates only, as a real robot's controller would. Kq and Bq are the study's constants unless
the movement carries a stiffness scale s(t): then tau = s(t) [Kq (q0 - q) + Bq (dq0 - dq)]
+ tau_G(q), the damping ratio kept.
"""
from dataclasses import asdict
from functools import cached_property

from whip_common.episodes import digest
from whip_common.movement import Movement
from whip_common.study import DAMPING_RATIO, N_JOINTS, STIFFNESS

from .arm_model import ArmModel
from .trajectory import minimum_jerk, stiffness_scale


class ImpedanceController:
    """The impedance law about a movement's virtual trajectory."""

    def __init__(self, stiffness=STIFFNESS, damping=None, arm: ArmModel = ArmModel()):
        """Kq and Bq as 4x4 nested sequences (Bq defaults to DAMPING_RATIO Kq)."""
        self.stiffness = tuple(tuple(float(v) for v in row) for row in stiffness)
        if damping is None:
            damping = [[DAMPING_RATIO * v for v in row] for row in self.stiffness]
        self.damping = tuple(tuple(float(v) for v in row) for row in damping)
        if any(len(row) != N_JOINTS for row in (*self.stiffness, *self.damping)) or \
                len(self.stiffness) != N_JOINTS or len(self.damping) != N_JOINTS:
            raise ValueError('stiffness and damping must be 4x4 matrices')
        self.arm = arm
        self.movement = None

    @cached_property
    def gains_sha256(self) -> str:
        """Return a hash of Kq, Bq and the arm model: the controller's part of a provenance."""
        return digest({'stiffness': self.stiffness, 'damping': self.damping,
                       'arm': asdict(self.arm)})

    def set_movement(self, movement: Movement) -> None:
        """Follow `movement` from now on."""
        movement.validate()
        self.movement = movement
        # Once the virtual trajectory holds its last target its reference is one constant.
        self._holding = self.reference_torque(movement.end)

    def reference_torque(self, t: float):
        """Return the state-independent part Kq q0(t) + Bq dq0(t), which can be precomputed."""
        q0, dq0 = minimum_jerk(self.movement, t)
        return [
            (k[0] * q0[0] + k[1] * q0[1] + k[2] * q0[2] + k[3] * q0[3])
            + (b[0] * dq0[0] + b[1] * dq0[1] + b[2] * dq0[2] + b[3] * dq0[3])
            for k, b in zip(self.stiffness, self.damping)
        ]

    def feedback_torque(self, reference, q, dq):
        """Return reference - Kq q - Bq dq + tau_G(q), for the measured q, dq."""
        # Unrolled: this runs once per control tick, the hot path of every episode.
        q1, q2, q3, q4 = q
        w1, w2, w3, w4 = dq
        r1, r2, r3, r4 = reference
        (k11, k12, k13, k14), (k21, k22, k23, k24), \
            (k31, k32, k33, k34), (k41, k42, k43, k44) = self.stiffness
        (b11, b12, b13, b14), (b21, b22, b23, b24), \
            (b31, b32, b33, b34), (b41, b42, b43, b44) = self.damping
        g1, g2, g3, g4 = self.arm.gravity_torque(q)
        return [
            r1 - (k11 * q1 + k12 * q2 + k13 * q3 + k14 * q4)
            - (b11 * w1 + b12 * w2 + b13 * w3 + b14 * w4) + g1,
            r2 - (k21 * q1 + k22 * q2 + k23 * q3 + k24 * q4)
            - (b21 * w1 + b22 * w2 + b23 * w3 + b24 * w4) + g2,
            r3 - (k31 * q1 + k32 * q2 + k33 * q3 + k34 * q4)
            - (b31 * w1 + b32 * w2 + b33 * w3 + b34 * w4) + g3,
            r4 - (k41 * q1 + k42 * q2 + k43 * q3 + k44 * q4)
            - (b41 * w1 + b42 * w2 + b43 * w3 + b44 * w4) + g4,
        ]

    def scaled_feedback_torque(self, reference, scale, q, dq):
        """Scale (reference - Kq q - Bq dq) + tau_G(q): the law with a stiffness scale."""
        gravity = self.arm.gravity_torque(q)
        return [
            scale * (r - (k[0] * q[0] + k[1] * q[1] + k[2] * q[2] + k[3] * q[3])
                     - (b[0] * dq[0] + b[1] * dq[1] + b[2] * dq[2] + b[3] * dq[3])) + g
            for r, k, b, g in zip(reference, self.stiffness, self.damping, gravity)
        ]

    def torque(self, t: float, q, dq):
        """
        Return the law at time t for the measured q, dq.

        The one law of both episode paths: the controller node calls it per joint state, the
        in-process episode per tick, so the two are equal by construction.
        """
        movement = self.movement
        reference = self._holding if t >= movement.end else self.reference_torque(t)
        if movement.stiffness_scale:
            return self.scaled_feedback_torque(reference, stiffness_scale(movement, t), q, dq)
        return self.feedback_torque(reference, q, dq)
