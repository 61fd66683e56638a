"""Target positions: the study's numbered targets (whip_common.study) and explicit xyz."""
import math

from .limits import check_target_distance
from .study import TARGETS


def spherical_to_xyz(radius: float, azimuth_deg: float, elevation_deg: float):
    """Shoulder-frame coordinates of a point at `radius`, azimuth and elevation (degrees)."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return (radius * math.cos(el) * math.cos(az),
            radius * math.cos(el) * math.sin(az),
            radius * math.sin(el))


def target_position(target) -> tuple:
    """Position of a numbered study target (1-6) or of an explicit (x, y, z)."""
    if isinstance(target, (int,)) and not isinstance(target, bool):
        if target not in TARGETS:
            raise ValueError(f'unknown target {target}: the study has targets 1-6')
        return spherical_to_xyz(*TARGETS[target])
    xyz = tuple(float(v) for v in target)
    if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
        raise ValueError('an xyz target needs three finite coordinates')
    check_target_distance(xyz)
    return xyz
