"""
A movement: the study's minimum-jerk primitive (9 numbers), optionally richer.

The study's movement is one minimum-jerk virtual trajectory from an initial to a final
posture in a duration D. Two extensions answer the paper's open questions and stay empty
by default, so a 9-parameter movement is exactly the study's:
- later submovements, each a minimum-jerk step from the previous submovement's target to
  its own, with its own duration and onset, overlapping and added to the first (the
  virtual trajectory is the first plus the increments of the later ones);
- a stiffness scale: Kq(t) = s(t) Kq with Bq(t) = s(t) Bq (the study's damping ratio kept),
  s piecewise linear through the given values spaced evenly over the movement, held after.
The JSON file format (`to_json`/`from_json`) is documented in docs/beyond/README.md.
"""
from dataclasses import dataclass
from functools import cached_property
import math
import struct
import zlib

from .study import N_JOINTS

MAX_DURATION = 60.0     # s: the longest movement accepted (an episode lasts 10 s at most)
MAX_LATER = 8           # later submovements accepted (the largest primitive has 2)
MAX_SCALE_KNOTS = 64    # stiffness scale values accepted (the primitives use a few)
# The stiffness scale's range: Kq(t) stays positive definite and within 4x the study's, so
# the impedance stays stable at the control periods the system runs (the plant's
# instability guard ends an episode that still diverges).
MIN_STIFFNESS_SCALE = 0.25
MAX_STIFFNESS_SCALE = 4.0


def check_part_counts(later: int, scale_knots: int) -> None:
    """Raise ValueError if a movement has more parts than any primitive uses."""
    if later > MAX_LATER or scale_knots > MAX_SCALE_KNOTS:
        raise ValueError(f'a movement has at most {MAX_LATER} later submovements and '
                         f'{MAX_SCALE_KNOTS} stiffness scale values, got {later} and '
                         f'{scale_knots}')


@dataclass(frozen=True)
class Submovement:
    """A later minimum-jerk submovement: to `target` (rad) in `duration` s from `onset` s."""

    target: tuple
    duration: float
    onset: float

    @property
    def numbers(self) -> list:
        """[target(4), duration, onset]."""
        return [*self.target, self.duration, self.onset]


@dataclass(frozen=True)
class Movement:
    """Nine numbers: initial posture q0i, final posture q0f (rad) and duration D (s)."""

    initial: tuple
    final: tuple
    duration: float
    later: tuple = ()              # Submovements after the first
    stiffness_scale: tuple = ()    # s(t) at evenly spaced times over the movement; () = 1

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
    def from_parts(cls, initial, final, duration, later=(), stiffness_scale=()) -> 'Movement':
        """
        Build from the two postures and D, each checked on its own; ValueError if malformed.

        `later` holds (target, duration, onset) of each later submovement.
        """
        initial, final = tuple(float(v) for v in initial), tuple(float(v) for v in final)
        for name, posture in (('initial', initial), ('final', final)):
            if len(posture) != N_JOINTS:
                raise ValueError(f'{name} posture needs {N_JOINTS} joint angles, '
                                 f'got {len(posture)}')
        later = tuple(Submovement(tuple(float(v) for v in target), float(length), float(onset))
                      for target, length, onset in later)
        movement = cls(initial, final, float(duration), later,
                       tuple(float(v) for v in stiffness_scale))
        movement.validate()
        return movement

    @classmethod
    def from_json(cls, data: dict) -> 'Movement':
        """Build from the JSON file format; ValueError if malformed."""
        if not isinstance(data, dict):
            raise ValueError('a movement is a JSON object with initial, final and duration')
        unknown = set(data) - {'initial', 'final', 'duration', 'submovements',
                               'stiffness_scale', 'note'}
        if unknown:
            raise ValueError(f'unknown movement fields: {", ".join(sorted(unknown))}')
        try:
            return cls.from_parts(data['initial'], data['final'], data['duration'],
                                  [(s['target'], s['duration'], s['onset'])
                                   for s in data.get('submovements', ())],
                                  data.get('stiffness_scale', ()))
        except (KeyError, TypeError) as error:
            raise ValueError(f'malformed movement: {error!r}') from None

    def to_json(self) -> dict:
        """Return the JSON file format: the study's three fields, and the extensions if used."""
        data = {'initial': list(self.initial), 'final': list(self.final),
                'duration': self.duration}
        if self.later:
            data['submovements'] = [{'target': list(s.target), 'duration': s.duration,
                                     'onset': s.onset} for s in self.later]
        if self.stiffness_scale:
            data['stiffness_scale'] = list(self.stiffness_scale)
        return data

    @property
    def params(self) -> list:
        """Return the 9-vector [q0i(4), q0f(4), D] of the first submovement."""
        return [*self.initial, *self.final, self.duration]

    @property
    def is_single(self) -> bool:
        """Whether this is the study's movement: one primitive, constant impedance."""
        return not self.later and not self.stiffness_scale

    @property
    def numbers(self) -> list:
        """Every number of the movement: params, then each later submovement, then s."""
        return [*self.params, *(v for s in self.later for v in s.numbers),
                *self.stiffness_scale]

    @cached_property
    def end(self) -> float:
        """
        When the virtual trajectory (and the stiffness scale) stops changing (s).

        Cached: the controller node reads it every control tick.
        """
        return max([self.duration, *(s.onset + s.duration for s in self.later)])

    @cached_property
    def movement_id(self) -> int:
        """
        Return a 32-bit id of the exact numbers (for the study's movement, of its 9 params).

        The controller's commands carry it, so the plant can tell that the controller
        follows the movement of its episode.
        """
        numbers = self.params if self.is_single else \
            [*self.numbers, len(self.later), len(self.stiffness_scale)]
        return zlib.crc32(struct.pack(f'<{len(numbers)}d', *numbers))

    def validate(self) -> None:
        """
        Raise ValueError unless the numbers make a movement the controller can follow.

        Every posture has 4 finite angles, durations are positive, onsets non-negative,
        stiffness scales in range, and there are no more parts than any primitive uses.
        """
        if len(self.initial) != N_JOINTS or len(self.final) != N_JOINTS:
            raise ValueError(f'postures need {N_JOINTS} joint angles each')
        check_part_counts(len(self.later), len(self.stiffness_scale))
        if any(len(s.target) != N_JOINTS for s in self.later):
            raise ValueError(f'a submovement target needs {N_JOINTS} joint angles')
        if not all(math.isfinite(v) for v in self.numbers):
            raise ValueError('movement parameters must be finite numbers')
        for duration in [self.duration, *(s.duration for s in self.later)]:
            if not 0.0 < duration <= MAX_DURATION:
                raise ValueError(f'duration must be positive, at most {MAX_DURATION} s, '
                                 f'got {duration}')
        if any(not 0.0 <= s.onset <= MAX_DURATION for s in self.later):
            raise ValueError(f'a submovement onset must be in [0, {MAX_DURATION}] s')
        if len(self.stiffness_scale) == 1:
            raise ValueError('a stiffness scale needs at least 2 values (or none)')
        if any(not MIN_STIFFNESS_SCALE <= v <= MAX_STIFFNESS_SCALE
               for v in self.stiffness_scale):
            raise ValueError(f'stiffness scales must be in [{MIN_STIFFNESS_SCALE}, '
                             f'{MAX_STIFFNESS_SCALE}] (stability guard)')
