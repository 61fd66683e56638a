"""
Identifying the whip from throws: the model's whip fields that reproduce what was seen.

Node mass, stiffness and damping shape the motion: they are fitted by least squares
(scipy's trust-region reflective method on their logarithms), each residual evaluation
simulating the thrown movements on the model with those fields and comparing its frames
with the ones seen, point by point. What is seen decides the rest:

- the plant's whip_state (Frames: every node's centre, exactly): the links are rigid, so
  neighbouring nodes lie one link length apart and the frames give the link length at once;
- a motion capture's markers (MarkerFrames: a few nodes, noisy, with gaps): the link
  length is fitted with the other three, and a marker not seen in a frame is left out.

The fit is deterministic, so a strike that identifies the same throws gets the same whip.

The model's form is the study's (25 nodes, one mass, stiffness and damping for all);
a real whip that is not of that form is fitted by the nearest of that form.
"""
from dataclasses import dataclass

import numpy as np
from whip_common.study import EPISODE_DURATION
from whip_mocap.capture import MarkerFrames
from whip_sim.model import WhipParams

from .simulator import Simulator, whip_of

FITTED = ('node_mass', 'stiffness', 'damping')
FITTED_FROM_MARKERS = ('node_mass', 'link_length', 'stiffness', 'damping')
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
    markers = isinstance(throws[0][1], MarkerFrames)
    fitted = FITTED_FROM_MARKERS if markers else FITTED
    known = {} if markers else {'link_length': float(np.mean(
        [f.link_length() for _, f in throws])) / WhipParams().link_length}
    start = start or {}
    x0 = np.log([min(max(start.get(n, 1.0), FACTOR_BOUNDS[0] * 1.001), FACTOR_BOUNDS[1] / 1.001)
                 for n in fitted])
    episodes = [0]
    difference = _marker_difference if markers else _difference

    def factors_of(x) -> dict:
        found = {**known, **{n: float(np.exp(v)) for n, v in zip(fitted, x)}}
        return {'link_length': found['link_length'], **{n: found[n] for n in FITTED}}

    def residuals(x):
        factors = factors_of(x)
        simulator = Simulator(whip_of(factors), control_period, duration, pool)
        for movement, _ in throws:
            if on_episode:
                on_episode(factors, movement)
        simulated = simulator.frames_of([(m, seen.stamps_ns) for m, seen in throws])
        episodes[0] += len(simulated)
        return np.concatenate([difference(frames, seen)
                               for frames, (_, seen) in zip(simulated, throws)])

    # Imported here: at the top of the module it cost every optimiser's start 0.5 s.
    from scipy.optimize import least_squares
    fit = least_squares(residuals, x0, bounds=(np.log(FACTOR_BOUNDS[0]),
                                               np.log(FACTOR_BOUNDS[1])),
                        method='trf', diff_step=1e-3, xtol=X_TOLERANCE, ftol=1e-10,
                        max_nfev=MAX_FIT_EVALUATIONS)
    seen = sum(int(np.count_nonzero(~np.isnan(f.positions[..., 0]))) for _, f in throws) \
        if markers else len(fit.fun) // 3
    rms = float(np.sqrt(2 * fit.cost / max(seen, 1)))     # over the points seen
    return Identified(factors_of(fit.x), rms, episodes[0])


def same_whip(a: dict, b: dict, tolerance: float = X_TOLERANCE) -> bool:
    """Return whether whips a and b (factors) differ by less than the fit's tolerance."""
    return set(a) == set(b) and all(abs(np.log(a[n] / b[n])) <= tolerance for n in a)


def _marker_difference(frames, seen: MarkerFrames) -> np.ndarray:
    """Marker positions simulated minus seen at the seen stamps; 0 where none was seen."""
    rows = _difference(frames, seen, np.asarray(seen.marker_nodes) - 1, seen.positions)
    return np.nan_to_num(rows, nan=0.0)


def _difference(frames, seen, chosen=slice(None), positions=None) -> np.ndarray:
    """
    Positions simulated minus seen, frame by frame at the seen stamps.

    `chosen` picks the simulated nodes that were seen (all, or the markers' nodes), and
    `positions` are what was seen of them (default: the seen Frames' nodes).
    """
    simulated = dict(zip(frames.stamps_ns, frames.nodes))
    positions = seen.nodes if positions is None else positions
    rows = []
    for stamp, observed in zip(seen.stamps_ns, positions):
        if stamp in simulated:
            rows.append(simulated[stamp][chosen] - observed)
        else:            # a seen frame past the simulated episode's end: a diverged whip
            rows.append(np.full_like(observed, 1.0))
    return np.asarray(rows).ravel()
