"""
Search spaces: how a parameter vector becomes a Movement, and the bounds searched.

`single` is the study's: [q0i(4), q0f(4), D] in the authors' bounds, and its vector is the
Movement's 9 params. The richer primitives append to it, in this order: each later
submovement as [target(4), duration, onset], then the stiffness scale as log2 s at
SCALE_KNOTS evenly spaced times (0 is the study's constant impedance, the middle of its
range, so DIRECT-L's first evaluation is the study's impedance).
"""
from dataclasses import dataclass
import math

from whip_common.movement import MAX_STIFFNESS_SCALE, MIN_STIFFNESS_SCALE, Movement
from whip_common.output import shown
from whip_common.study import N_JOINTS

PI = math.pi
# The study's bounds on [q0i(4), q0f(4), D] (the authors' code).
LOWER_BOUNDS = (-0.5 * PI, -0.5 * PI, -0.5 * PI, 0.0, 0.1 * PI, -0.5 * PI, -0.5 * PI, 0.0, 0.4)
UPPER_BOUNDS = (-0.1 * PI, 0.5 * PI, 0.5 * PI, 0.9 * PI, PI, 0.5 * PI, 0.5 * PI, 0.9 * PI, 1.5)
# A later submovement: its target in the final posture's bounds, duration and onset (s).
SUBMOVEMENT_LOWER = (*LOWER_BOUNDS[N_JOINTS:2 * N_JOINTS], 0.2, 0.0)
SUBMOVEMENT_UPPER = (*UPPER_BOUNDS[N_JOINTS:2 * N_JOINTS], 1.5, 1.2)
SCALE_KNOTS = 3           # s(t) at the start, the middle and the end of the movement
LOG2_SCALE_BOUNDS = (math.log2(MIN_STIFFNESS_SCALE), math.log2(MAX_STIFFNESS_SCALE))
SINGLE_NAMES = ('q0i1', 'q0i2', 'q0i3', 'q0i4', 'q0f1', 'q0f2', 'q0f3', 'q0f4', 'D')


@dataclass(frozen=True)
class Primitive:
    """A family of movements searched as one vector: submovements, stiffness knots."""

    name: str
    submovements: int
    scale_knots: int
    description: str

    @property
    def size(self) -> int:
        """How many numbers the vector has."""
        return len(LOWER_BOUNDS) + 6 * (self.submovements - 1) + self.scale_knots

    @property
    def lower(self) -> tuple:
        """Lower bounds of the vector."""
        return (*LOWER_BOUNDS, *SUBMOVEMENT_LOWER * (self.submovements - 1),
                *(LOG2_SCALE_BOUNDS[0],) * self.scale_knots)

    @property
    def upper(self) -> tuple:
        """Upper bounds of the vector."""
        return (*UPPER_BOUNDS, *SUBMOVEMENT_UPPER * (self.submovements - 1),
                *(LOG2_SCALE_BOUNDS[1],) * self.scale_knots)

    @property
    def names(self) -> list:
        """Return a name per number of the vector."""
        later = [f'{name}{k}' for k in range(2, self.submovements + 1)
                 for name in ('g1_', 'g2_', 'g3_', 'g4_', 'D', 'T')]
        return [*SINGLE_NAMES, *later, *(f'log2s{j}' for j in range(self.scale_knots))]

    def movement(self, params) -> Movement:
        """Return the Movement of a vector; ValueError if it has the wrong length or is invalid."""
        values = [float(v) for v in params]
        if len(values) != self.size:
            raise ValueError(f'a {self.name} movement has {self.size} parameters, '
                             f'got {len(values)}')
        n = len(LOWER_BOUNDS)
        if self.name == 'single':
            return Movement.from_params(values)
        rest = values[n:]
        later = [(rest[i:i + N_JOINTS], rest[i + N_JOINTS], rest[i + N_JOINTS + 1])
                 for i in range(0, 6 * (self.submovements - 1), 6)]
        scale = [2.0 ** v for v in rest[6 * (self.submovements - 1):]]
        return Movement.from_parts(values[:N_JOINTS], values[N_JOINTS:n - 1], values[n - 1],
                                   later, scale)

    def vector(self, movement: Movement) -> list:
        """Return the vector of a movement of this family (log2 of its stiffness scale)."""
        return [*movement.params, *(v for s in movement.later for v in s.numbers),
                *(math.log2(v) for v in movement.stiffness_scale)]


PRIMITIVES = {p.name: p for p in (
    Primitive('single', 1, 0, "the study's: one minimum-jerk movement, constant impedance"),
    Primitive('double', 2, 0, 'two overlapping minimum-jerk submovements'),
    Primitive('triple', 3, 0, 'three overlapping minimum-jerk submovements'),
    Primitive('impedance', 1, SCALE_KNOTS, 'one submovement, stiffness scaled in time'),
    Primitive('double-impedance', 2, SCALE_KNOTS,
              'two submovements, stiffness scaled in time'),
)}
DEFAULT_PRIMITIVE = 'single'


def primitive_of(movement: Movement) -> Primitive:
    """Return the family a movement belongs to; ValueError if none has its shape."""
    shape = (len(movement.later) + 1, len(movement.stiffness_scale))
    for family in PRIMITIVES.values():
        if (family.submovements, family.scale_knots) == shape:
            return family
    raise ValueError(f'no primitive has {shape[0]} submovements and {shape[1]} stiffness '
                     'values')


def primitive(name: str) -> Primitive:
    """Return the primitive called `name`; ValueError naming the known ones otherwise."""
    if name not in PRIMITIVES:
        raise ValueError(f'unknown primitive {shown(name)}: use one of {", ".join(PRIMITIVES)}')
    return PRIMITIVES[name]
