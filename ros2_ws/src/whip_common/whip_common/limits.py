"""
The physical limits every parameter and request is checked against, each in one place.

A value inside a parameter's type can still aim the system at harm: a real-time factor so
small that a tick sleeps for days, a stiffness that makes the arm diverge, a target a
kilometre away. These bounds are what the plant, the controller and the optimiser accept.
"""
import math

from .study import STIFFNESS, TIMESTEP

MAX_CONTROL_PERIOD = 0.01          # s: 100 Hz, the slowest loop an impedance law runs at
MIN_REALTIME_FACTOR = 0.05         # a 2.1 s episode in 42 s of wall time at the slowest
MAX_REALTIME_FACTOR = 100.0
MAX_TARGET_DISTANCE = 5.0          # m from the shoulder: twice the arm and whip's reach
# A stiffness (or damping) matrix is symmetric positive definite, its largest eigenvalue at
# most this many times the study's Kq's: beyond it the arm diverges at a 1 ms period.
MAX_GAIN_FACTOR = 10.0
SYMMETRY_TOLERANCE = 1e-9          # relative
MAX_SEED = 2**31 - 1               # the seeds of the stochastic optimisers, campaigns, atlases


def check_control_period(period: float) -> float:
    """Return a control period, or raise ValueError unless within [step, MAX_CONTROL_PERIOD]."""
    if not (math.isfinite(period) and TIMESTEP - 1e-15 <= period <= MAX_CONTROL_PERIOD):
        raise ValueError(f'control_period must be in [{TIMESTEP:g}, {MAX_CONTROL_PERIOD:g}] s, '
                         f'got {period}')
    return period


def check_realtime_factor(factor: float) -> float:
    """Return a real-time factor (> 0), or raise ValueError outside its bounds."""
    if not (math.isfinite(factor) and MIN_REALTIME_FACTOR <= factor <= MAX_REALTIME_FACTOR):
        raise ValueError(f'realtime_factor must be in [{MIN_REALTIME_FACTOR:g}, '
                         f'{MAX_REALTIME_FACTOR:g}] (or 0 for lockstep), got {factor}')
    return factor


def check_target_distance(xyz) -> None:
    """Raise ValueError for a target farther than MAX_TARGET_DISTANCE from the shoulder."""
    distance = math.sqrt(sum(v * v for v in xyz))
    if distance > MAX_TARGET_DISTANCE:
        raise ValueError(f'a target {distance:.3g} m from the shoulder is out of reach: '
                         f'targets lie within {MAX_TARGET_DISTANCE:g} m')


def check_gains(matrix, what: str) -> None:
    """Raise ValueError unless a 4x4 gain matrix is symmetric positive definite and bounded."""
    import numpy as np
    gains = np.asarray(matrix, float)
    if not np.allclose(gains, gains.T, rtol=SYMMETRY_TOLERANCE, atol=0.0):
        raise ValueError(f'{what} must be symmetric')
    eigenvalues = np.linalg.eigvalsh(gains)
    bound = MAX_GAIN_FACTOR * float(np.linalg.eigvalsh(np.asarray(STIFFNESS)).max())
    if eigenvalues.min() <= 0:
        raise ValueError(f'{what} must be positive definite (eigenvalues '
                         f'{", ".join(f"{v:.3g}" for v in eigenvalues)})')
    if eigenvalues.max() > bound:
        raise ValueError(f'{what} has an eigenvalue of {eigenvalues.max():.3g}, above the bound '
                         f"{bound:.3g} ({MAX_GAIN_FACTOR:g} times the study's stiffness)")


MIN_RATE = 1e-3                    # Hz: a message rate's least (0 turns it off)


def check_rate(rate: float, what: str) -> float:
    """Return a message rate: 0 (off) or at least MIN_RATE; ValueError otherwise."""
    if rate != 0.0 and not (math.isfinite(rate) and rate >= MIN_RATE):
        raise ValueError(f'{what} must be 0 (off) or at least {MIN_RATE:g} Hz, got {rate}')
    return rate


def check_seed(seed: int) -> int:
    """Return a seed, or raise ValueError unless it is in 1..MAX_SEED."""
    if not 1 <= seed <= MAX_SEED:
        raise ValueError(f'seed must be in 1..{MAX_SEED}, got {seed}')
    return seed
