"""
Whether a whip can strike a point at all: its full stretch, and what the atlas covers.

A hit is a scored node's centre within HIT_DISTANCE of the target's centre, so no movement
strikes a point farther from the shoulder than the arm and whip stretched in a line plus
that distance. The atlas gives a second, tighter bound for the model: how far its sweeps
reached in the target's direction with the primitive's bounds; a target beyond that by
more than a hit distance and ATLAS_SLACK is one the planner has nothing to start from. Only
a whole atlas (a build that finished: `complete`) bounds the reach; a partial one has not
looked everywhere.
"""
from dataclasses import dataclass
import math

import numpy as np
from whip_sim.model import ArmParams, WhipParams

from .atlas import direction_bins
from .simulator import HIT_DISTANCE

ATLAS_SLACK = 0.05        # m the planner's steps may take a pass past the atlas's sweeps


@dataclass(frozen=True)
class Reach:
    """A target against a whip's reach: the margin (m, negative beyond) and the verdict."""

    margin_m: float           # the bound less the target's distance (inside: positive)
    out_of_reach: bool
    why: str                  # one line: what bounds it

    def as_dict(self) -> dict:
        """Return the JSON keys of a strike's result."""
        return {'out_of_reach': self.out_of_reach, 'reach_margin_m': self.margin_m}


def full_stretch(whip: WhipParams = None) -> float:
    """Return the arm and whip stretched in a line (m): shoulder to the tip's centre."""
    whip, arm = whip or WhipParams(), ArmParams()
    return arm.upper_arm_length + arm.forearm_length + whip.nodes * whip.link_length


def reach(xyz, whip: WhipParams = None, atlas=None) -> Reach:
    """
    Return whether `whip` (the model by default) can strike `xyz` at all.

    With `atlas` (the model's, built whole) its reach in the target's direction bounds it too.
    """
    distance = math.dist((0.0, 0.0, 0.0), xyz)
    stretch = full_stretch(whip)
    if distance > stretch + HIT_DISTANCE:
        return Reach(stretch - distance, True, f'the target is {distance:.3f} m from the '
                     f"shoulder, {distance - stretch:.3f} m beyond the whip's full stretch "
                     f'({stretch:.3f} m; a hit needs a node within {HIT_DISTANCE:.3f} m)')
    if atlas is not None and atlas.meta.get('complete'):
        swept = float(atlas.direction_reach[direction_bins(np.asarray([xyz], float))[0]])
        if distance > swept + HIT_DISTANCE + ATLAS_SLACK:
            return Reach(swept - distance, True, f'the target is {distance:.3f} m from the '
                         f"shoulder; in its direction the atlas's strikes reach {swept:.3f} "
                         "m with the primitive's bounds")
    return Reach(stretch - distance, False, f"within the whip's full stretch "
                 f'({stretch:.3f} m) by {stretch - distance:.3f} m')
