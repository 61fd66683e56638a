"""The study's six targets (shoulder frame, metres) and arbitrary xyz targets."""
import math

NEAR_RADIUS = 1.995   # what the authors' code used for targets 1-3 (the paper says R - 0.4)
FAR_RADIUS = 2.385    # 0.294 + 0.291 + 25 * 0.072: arm plus whip, fully extended

# target number -> (radius, azimuth deg, elevation deg)
SPHERICAL = {
    1: (NEAR_RADIUS, 0.0, 0.0),
    2: (NEAR_RADIUS, 45.0, 0.0),
    3: (NEAR_RADIUS, 45.0, 45.0),
    4: (FAR_RADIUS, 0.0, 0.0),
    5: (FAR_RADIUS, 45.0, 0.0),
    6: (FAR_RADIUS, 45.0, 45.0),
}


def spherical_to_xyz(radius: float, azimuth_deg: float, elevation_deg: float):
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return (radius * math.cos(el) * math.cos(az),
            radius * math.cos(el) * math.sin(az),
            radius * math.sin(el))


def target_position(target) -> tuple:
    """Position of a numbered study target (1-6) or of an explicit (x, y, z)."""
    if isinstance(target, (int,)) and not isinstance(target, bool):
        if target not in SPHERICAL:
            raise ValueError(f'unknown target {target}: the study has targets 1-6')
        return spherical_to_xyz(*SPHERICAL[target])
    xyz = tuple(float(v) for v in target)
    if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
        raise ValueError('an xyz target needs three finite coordinates')
    return xyz
