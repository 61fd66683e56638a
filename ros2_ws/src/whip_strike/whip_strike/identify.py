"""
Identifying the whip from throws: the model's whip fields that reproduce what was seen.

A motion capture (the plant's whip_state) sees every node's centre during a throw. The
links are rigid, so neighbouring nodes lie one link length apart: the frames give the
link length at once. Node mass, stiffness and damping shape the motion: they are fitted
by least squares (scipy's trust-region reflective method on their logarithms), each
residual evaluation simulating the thrown movements on the model with those fields and
comparing its frames with the ones seen, node by node. The fit is deterministic, so a
strike that identifies the same throws gets the same whip.

The model's form is the study's (25 nodes, one mass, stiffness and damping for all);
a real whip that is not of that form is fitted by the nearest of that form.
"""
from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares
from whip_common.study import EPISODE_DURATION
from whip_sim.model import WhipParams

from .simulator import Simulator, whip_of

FITTED = ('node_mass', 'stiffness', 'damping')
FACTOR_BOUNDS = (0.4, 2.5)       # of the model's value
MAX_FIT_EVALUATIONS = 40         # residual evaluations (each simulates every throw used)
THROWS_USED = 3                  # the latest throws fitted
X_TOLERANCE = 1e-3               # on log factors: 0.1% of each field


@dataclass(frozen=True)
class Identified:
    """The whip fitted to throws: its fields as factors of the model's, and how well."""

    factors: dict                # node_mass, link_length, stiffness, damping
    rms_m: float                 # root-mean-square node position error over the frames
    episodes: int                # simulated episodes the fit took

    @property
    def whip(self) -> WhipParams:
        """Return the fitted whip."""
        return whip_of(self.factors)


def identify(throws, control_period: float, duration: float = EPISODE_DURATION,
             start: dict = None, on_episode=None, pool=None) -> Identified:
    """
    Fit the whip to throws [(Movement, Frames seen)] (the latest THROWS_USED with frames).

    `start` (factors) begins the fit (default: the model); `on_episode(factors, movement)`
    hears of each simulated episode; with `pool` (whip_search.pool.Pool) the throws of
    a residual are simulated side by side.
    """
    throws = [(m, f) for m, f in throws if len(f.stamps_ns) > 1][-THROWS_USED:]
    if not throws:
        raise ValueError('no frames to identify the whip from')
    nominal = WhipParams()
    link = float(np.mean([f.link_length() for _, f in throws])) / nominal.link_length
    start = start or {}
    x0 = np.log([min(max(start.get(n, 1.0), FACTOR_BOUNDS[0] * 1.001), FACTOR_BOUNDS[1] / 1.001)
                 for n in FITTED])
    episodes = [0]

    def factors_of(x) -> dict:
        return {'link_length': link, **{n: float(np.exp(v)) for n, v in zip(FITTED, x)}}

    def residuals(x):
        factors = factors_of(x)
        simulator = Simulator(whip_of(factors), control_period, duration, pool)
        for movement, _ in throws:
            if on_episode:
                on_episode(factors, movement)
        simulated = simulator.frames_of([(m, seen.stamps_ns) for m, seen in throws])
        episodes[0] += len(simulated)
        return np.concatenate([_difference(frames, seen)
                               for frames, (_, seen) in zip(simulated, throws)])

    fit = least_squares(residuals, x0, bounds=(np.log(FACTOR_BOUNDS[0]),
                                               np.log(FACTOR_BOUNDS[1])),
                        method='trf', diff_step=1e-3, xtol=X_TOLERANCE, ftol=1e-10,
                        max_nfev=MAX_FIT_EVALUATIONS)
    size = max(len(fit.fun) // 3, 1)
    rms = float(np.sqrt(2 * fit.cost / size))
    return Identified(factors_of(fit.x), rms, episodes[0])


def same_whip(a: dict, b: dict, tolerance: float = X_TOLERANCE) -> bool:
    """Return whether whips a and b (factors) differ by less than the fit's tolerance."""
    return set(a) == set(b) and all(abs(np.log(a[n] / b[n])) <= tolerance for n in a)


def _difference(frames, seen) -> np.ndarray:
    """Node positions simulated minus seen, frame by frame at the seen stamps."""
    simulated = dict(zip(frames.stamps_ns, frames.nodes))
    rows = []
    for stamp, nodes in zip(seen.stamps_ns, seen.nodes):
        if stamp in simulated:
            rows.append(simulated[stamp] - nodes)
        else:            # a seen frame past the simulated episode's end: a diverged whip
            rows.append(np.full_like(nodes, 1.0))
    return np.asarray(rows).ravel()
