"""The virtual trajectory of a movement (minimum jerk) and its stiffness scale."""
import math

from whip_common.movement import Movement
from whip_common.study import N_JOINTS


def minimum_jerk(movement: Movement, t: float):
    """
    Virtual posture q0(t) and velocity dq0(t); holds the last target after the end.

    The first submovement goes from q0i to q0f in D; each later one adds the minimum-jerk
    step from the previous target to its own, from its onset (Flash and Henis 1991).
    From `movement.end` on every submovement counts as complete: onset + duration rounds,
    and a step left a rounding short of its end would make the hold differ by ulps.
    """
    if t >= movement.end:
        t = math.inf
    q0, dq0 = _step(movement.initial, movement.final, movement.duration, t)
    previous = movement.final
    for submovement in movement.later:
        step, rate = _step(previous, submovement.target, submovement.duration,
                           t - submovement.onset)
        q0 = [a + b - c for a, b, c in zip(q0, step, previous)]
        dq0 = [a + b for a, b in zip(dq0, rate)]
        previous = submovement.target
    return q0, dq0


def _step(start, goal, duration, t):
    """Minimum jerk from `start` to `goal` in `duration`, at time t since its onset."""
    if t >= duration:
        return list(goal), [0.0] * N_JOINTS
    s = max(t, 0.0) / duration
    shape = s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
    rate = s * s * (30.0 + s * (-60.0 + 30.0 * s)) / duration
    return ([a + (b - a) * shape for a, b in zip(start, goal)],
            [(b - a) * rate for a, b in zip(start, goal)])


def stiffness_scale(movement: Movement, t: float) -> float:
    """s(t): linear between the movement's scale values, spaced evenly over 0..end."""
    values = movement.stiffness_scale
    if not values:
        return 1.0
    end = movement.end
    if t >= end:
        return values[-1]
    position = max(t, 0.0) / end * (len(values) - 1)
    index = min(int(position), len(values) - 2)
    fraction = position - index
    return values[index] + (values[index + 1] - values[index]) * fraction
