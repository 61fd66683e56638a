"""The virtual trajectory of a movement: minimum jerk between its two postures."""
from whip_common.movement import Movement
from whip_common.study import N_JOINTS


def minimum_jerk(movement: Movement, t: float):
    """Virtual posture q0(t) and velocity dq0(t); holds q0f after the movement ends."""
    duration = movement.duration
    if t >= duration:
        return list(movement.final), [0.0] * N_JOINTS
    s = max(t, 0.0) / duration
    shape = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    rate = s * s * (30.0 + s * (-60.0 + 30.0 * s)) / duration
    q0 = [a + (b - a) * shape for a, b in zip(movement.initial, movement.final)]
    dq0 = [(b - a) * rate for a, b in zip(movement.initial, movement.final)]
    return q0, dq0
