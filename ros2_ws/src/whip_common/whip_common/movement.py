"""The movement primitive's parameters: two postures and a duration (the study's 9 numbers)."""
import math
import struct
import zlib
from dataclasses import dataclass
from functools import cached_property

from .study import N_JOINTS

MAX_DURATION = 60.0     # s: the longest movement accepted (an episode lasts 10 s at most)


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

    @classmethod
    def from_parts(cls, initial, final, duration) -> 'Movement':
        """Build from the two postures and D, each checked on its own; ValueError if malformed."""
        initial, final = tuple(float(v) for v in initial), tuple(float(v) for v in final)
        for name, posture in (('initial', initial), ('final', final)):
            if len(posture) != N_JOINTS:
                raise ValueError(f'{name} posture needs {N_JOINTS} joint angles, '
                                 f'got {len(posture)}')
        movement = cls(initial, final, float(duration))
        movement.validate()
        return movement

    @property
    def params(self) -> list:
        """The 9-vector [q0i(4), q0f(4), D]."""
        return [*self.initial, *self.final, self.duration]

    @cached_property
    def movement_id(self) -> int:
        """A 32-bit id of the exact parameters.

        The controller's commands carry it, so the plant can tell that the controller
        follows the movement of its episode.
        """
        return zlib.crc32(struct.pack(f'<{len(self.params)}d', *self.params))

    def validate(self) -> None:
        """Raise ValueError unless both postures have 4 finite angles and D is positive."""
        if len(self.initial) != N_JOINTS or len(self.final) != N_JOINTS:
            raise ValueError(f'postures need {N_JOINTS} joint angles each')
        if not all(math.isfinite(v) for v in self.params):
            raise ValueError('movement parameters must be finite numbers')
        if not 0.0 < self.duration <= MAX_DURATION:
            raise ValueError(f'duration must be positive, at most {MAX_DURATION} s, '
                             f'got {self.duration}')
