"""
The strike's judging protocol: which targets and whips judge it, fixed before tuning.

docs/beyond/strike-protocol.md states this protocol in words; these are its numbers.

- The workspace: the directions from the shoulder, in 15 deg cells of azimuth -45..90 deg
  and elevation -30..60 deg, that a reference sample of the primitive's movements (a
  scrambled Sobol sequence, REFERENCE_SEED, REFERENCE_MOVEMENTS movements, simulated once
  each on the model with no target) crosses beyond REFERENCE_RADIUS; a point is reachable
  by a whip if it lies in such a direction, no farther than that whip's full reach (arm and
  whip stretched) plus the hit distance.
- Judged targets: the six study targets, JUDGED_INSIDE points drawn inside (radius uniform
  in INSIDE_RADIUS) and JUDGED_EDGE at the edge (at the model's full reach, 2.385 m, where
  targets 4-6 lie), directions uniform over the workspace's area; JUDGED_TARGET_SEED.
- Judged whips: JUDGED_WHIPS, each of node mass, link length, stiffness and damping the
  model's times a factor uniform in 1 +- WHIP_SPREAD; JUDGED_WHIP_SEED.
- Tuning: the same laws with TUNING_TARGET_SEED (TUNING_INSIDE + TUNING_EDGE targets) and
  TUNING_WHIP_SEED (TUNING_WHIPS whips), seeds used nowhere else; every setting of the
  planner and identification is chosen on these alone.

The second study (docs/beyond/strike-protocol-2.md, the STUDY2_ constants): the same laws,
STUDY2_INSIDE + STUDY2_EDGE targets and STUDY2_WHIPS whips, with seeds read off the commit
that froze the method; three columns (ideal sensing, the motion capture, the motion capture
on the wall clock), at STUDY2_PERIOD, the wall clock on the first STUDY2_WALL_CASES whip
cases.
"""
from dataclasses import dataclass
import math

import numpy as np
from whip_common.study import TARGETS
from whip_common.targets import spherical_to_xyz, target_position

from .beyond import full_reach, HIT_DISTANCE, PERTURBED

REFERENCE_SEED = 9001
REFERENCE_MOVEMENTS = 256
REFERENCE_RADIUS = 1.8           # m
SECTOR_AZIMUTH = (-45.0, 90.0)   # deg
SECTOR_ELEVATION = (-30.0, 60.0)
SECTOR_CELL_DEG = 15.0
INSIDE_RADIUS = (1.5, 2.25)      # m
JUDGED_TARGET_SEED = 24001
JUDGED_INSIDE = 12
JUDGED_EDGE = 12
TUNING_TARGET_SEED = 24002
TUNING_INSIDE = 4
TUNING_EDGE = 4
WHIP_SPREAD = 0.3
JUDGED_WHIP_SEED = 30001
JUDGED_WHIPS = 8
TUNING_WHIP_SEED = 30002
TUNING_WHIPS = 4
MAX_THROWS = 10
STUDY_TARGETS = tuple(TARGETS)   # the study's six, judged with the drawn targets
# Read off the commit that froze the method (64c6252 cde0e11...): its first 7 and next 7
# hexadecimal digits (docs/beyond/strike-protocol-2.md).
STUDY2_TARGET_SEED = 0x64c6252
STUDY2_WHIP_SEED = 0xcde0e11
STUDY2_INSIDE = 5
STUDY2_EDGE = 5
STUDY2_WHIPS = 5
STUDY2_PERIOD = 0.001            # s: a robot's 1 kHz, for all three columns
STUDY2_WALL_CASES = 30


@dataclass(frozen=True)
class Target:
    """A judged (or tuning) target: its name, where it lies, and what kind it is."""

    name: str           # 'T1'..'T6', 'in1'.., 'edge1'..
    xyz: tuple
    kind: str           # 'study', 'inside' or 'edge'


def sector_cell(azimuth: float, elevation: float):
    """Return the workspace cell (i, j) of a direction, or None outside the sector."""
    if not (SECTOR_AZIMUTH[0] <= azimuth < SECTOR_AZIMUTH[1]
            and SECTOR_ELEVATION[0] <= elevation < SECTOR_ELEVATION[1]):
        return None
    return (int((azimuth - SECTOR_AZIMUTH[0]) // SECTOR_CELL_DEG),
            int((elevation - SECTOR_ELEVATION[0]) // SECTOR_CELL_DEG))


def direction_of(xyz) -> tuple:
    """Return (azimuth, elevation) of a point from the shoulder, in degrees."""
    x, y, z = xyz
    return (math.degrees(math.atan2(y, x)),
            math.degrees(math.atan2(z, math.hypot(x, y))))


def reference_cells(sweeps) -> set:
    """Return the workspace cells a reference sample's sweeps cross beyond REFERENCE_RADIUS."""
    cells = set()
    for positions in sweeps:
        points = positions.reshape(-1, 3)
        points = points[np.linalg.norm(points, axis=1) > REFERENCE_RADIUS]
        for xyz in points[::7]:
            cell = sector_cell(*direction_of(xyz))
            if cell is not None:
                cells.add(cell)
    return cells


def draw_targets(cells: set, seed: int, inside: int, edge: int) -> list:
    """Return `inside` + `edge` targets drawn over the workspace cells (see the module)."""
    rng = np.random.default_rng(seed)
    low, high = (math.sin(math.radians(e)) for e in SECTOR_ELEVATION)
    targets = []
    for kind, count in (('inside', inside), ('edge', edge)):
        while sum(t.kind == kind for t in targets) < count:
            azimuth = rng.uniform(*SECTOR_AZIMUTH)
            elevation = math.degrees(math.asin(rng.uniform(low, high)))
            radius = rng.uniform(*INSIDE_RADIUS) if kind == 'inside' else full_reach()
            if sector_cell(azimuth, elevation) not in cells:
                continue
            number = sum(t.kind == kind for t in targets) + 1
            name = f'{"in" if kind == "inside" else "edge"}{number}'
            targets.append(Target(name, tuple(float(v) for v in spherical_to_xyz(
                radius, azimuth, elevation)), kind))
    return targets


def judged_targets(cells: set) -> list:
    """Return the judged targets: the six study targets, then the drawn ones."""
    study = [Target(f'T{t}', tuple(float(v) for v in target_position(t)), 'study')
             for t in STUDY_TARGETS]
    return study + draw_targets(cells, JUDGED_TARGET_SEED, JUDGED_INSIDE, JUDGED_EDGE)


def study2_targets(cells: set) -> list:
    """Return the second study's judged targets: the six study targets, then the drawn ones."""
    study = [Target(f'T{t}', tuple(float(v) for v in target_position(t)), 'study')
             for t in STUDY_TARGETS]
    return study + draw_targets(cells, STUDY2_TARGET_SEED, STUDY2_INSIDE, STUDY2_EDGE)


def study2_whips() -> list:
    """Return the second study's judged whips."""
    return draw_whips(STUDY2_WHIP_SEED, STUDY2_WHIPS, 'v')


def tuning_targets(cells: set) -> list:
    """Return the tuning targets (drawn with their own seed)."""
    return draw_targets(cells, TUNING_TARGET_SEED, TUNING_INSIDE, TUNING_EDGE)


def draw_whips(seed: int, count: int, prefix: str) -> list:
    """Return [(label, factors)]: each whip field scaled by a factor in 1 +- WHIP_SPREAD."""
    rng = np.random.default_rng(seed)
    return [(f'{prefix}{k + 1}', {name: float(v) for name, v in zip(
        PERTURBED, rng.uniform(1 - WHIP_SPREAD, 1 + WHIP_SPREAD, len(PERTURBED)))})
        for k in range(count)]


def judged_whips() -> list:
    """Return the judged whips."""
    return draw_whips(JUDGED_WHIP_SEED, JUDGED_WHIPS, 'w')


def tuning_whips() -> list:
    """Return the tuning whips."""
    return draw_whips(TUNING_WHIP_SEED, TUNING_WHIPS, 'tw')


def reachable(target: Target, factors: dict, cells: set) -> bool:
    """Whether a whip can reach a target: in the workspace, within its full reach + a hit."""
    in_workspace = target.kind == 'study' or sector_cell(*direction_of(target.xyz)) in cells
    return in_workspace and \
        math.dist((0, 0, 0), target.xyz) <= full_reach(factors) + HIT_DISTANCE


def reference_sweep(params):
    """Task: one reference movement's sweep on the model, as the cells it crosses."""
    from whip_common.movement import Movement
    from whip_strike.simulator import Simulator
    global _reference_simulator
    if _reference_simulator is None:
        _reference_simulator = Simulator()
    sweep = _reference_simulator.sweep(Movement.from_params(params))
    return sorted(reference_cells([sweep.positions]))


_reference_simulator = None


def reference_sample() -> list:
    """Return the reference movements: REFERENCE_MOVEMENTS of a scrambled Sobol sequence."""
    from scipy.stats import qmc
    from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
    unit = qmc.Sobol(len(LOWER_BOUNDS), scramble=True, seed=REFERENCE_SEED).random_base2(
        round(math.log2(REFERENCE_MOVEMENTS)))
    low, high = np.asarray(LOWER_BOUNDS), np.asarray(UPPER_BOUNDS)
    return [tuple(float(v) for v in low + u * (high - low)) for u in unit]
