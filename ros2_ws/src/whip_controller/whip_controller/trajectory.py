"""The movement primitive: a minimum-jerk virtual trajectory between two postures."""
import math
from dataclasses import dataclass

N_JOINTS = 4


@dataclass(frozen=True)
class Movement:
    """Nine numbers: initial posture q0i, final posture q0f (rad) and duration D (s)."""

    initial: tuple
    final: tuple
    duration: float

    @classmethod
    def from_params(cls, params) -> 'Movement':
        """Build from the study's 9-vector [q0i(4), q0f(4), D]; raise ValueError if malformed."""
        values = [float(v) for v in params]
        if len(values) != 2 * N_JOINTS + 1:
            raise ValueError(f'a movement has {2 * N_JOINTS + 1} parameters, got {len(values)}')
        movement = cls(tuple(values[:N_JOINTS]), tuple(values[N_JOINTS:-1]), values[-1])
        movement.validate()
        return movement

    @property
    def params(self) -> list:
        return [*self.initial, *self.final, self.duration]

    def validate(self) -> None:
        if len(self.initial) != N_JOINTS or len(self.final) != N_JOINTS:
            raise ValueError(f'postures need {N_JOINTS} joint angles each')
        if not all(math.isfinite(v) for v in self.params):
            raise ValueError('movement parameters must be finite numbers')
        if self.duration <= 0.0:
            raise ValueError(f'duration must be positive, got {self.duration}')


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
