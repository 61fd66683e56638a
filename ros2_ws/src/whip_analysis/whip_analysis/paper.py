"""The paper's analyses on our own reproduction: Tables 1-2, Figures 2, 7, 8. No ROS."""
from dataclasses import dataclass

import numpy as np
from whip_common.movement import Movement
from whip_common.study import N_JOINTS, STIFFNESS
from whip_common.targets import target_position
from whip_controller.arm_model import ArmModel
from whip_controller.trajectory import minimum_jerk
from whip_search.evaluation_log import read_log
from whip_search.pool import episode_runner
from whip_search.primitives import LOWER_BOUNDS, UPPER_BOUNDS
from whip_search.target_search import TargetSearch

from .analysis import (
    contributions,
    eigenmovement_weights,
    miss_deviation,
    sampled_hand_path,
    task_velocity_weights,
)

# The paper's Table 2: PSD (m), normal, centroid.
PAPER_TABLE2 = {
    1: (0.012, (-0.002, -0.976, 0.220), (0.076, -0.050, -0.102)),
    2: (0.059, (-0.426, 0.711, -0.560), (0.082, 0.065, -0.197)),
    3: (0.039, (-0.361, 0.744, -0.562), (0.181, -0.058, -0.154)),
    4: (0.014, (0.085, -0.984, 0.158), (0.090, -0.059, -0.183)),
    5: (0.065, (0.686, -0.689, 0.235), (0.011, 0.062, -0.244)),
    6: (0.026, (0.566, -0.748, -0.347), (0.156, -0.097, -0.247)),
}
SENSITIVITY_STEP = (0.02,) * 8 + (0.005,)        # first stride: rad for angles, s for D
SENSITIVITY_RESOLUTION = 1e-3                    # rad / s
PARAMETER_NAMES = ('q0i J1', 'q0i J2', 'q0i J3', 'q0i J4', 'q0f J1', 'q0f J2', 'q0f J3',
                   'q0f J4', 'D')


@dataclass
class Trace:
    """Joint state of an episode at every control tick, and the virtual trajectory."""

    times: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    q0: np.ndarray
    duration: float


def trace_episode(runner, params, target) -> Trace:
    """Return the trace of a movement (a Movement, or the 9 params) until the episode ends."""
    movement = params if isinstance(params, Movement) else Movement.from_params(params)
    samples = []
    runner.run(movement, target_position(target),
               observer=lambda t, q, dq: samples.append((t, *q, *dq)))
    data = np.array(samples)
    q0 = np.array([minimum_jerk(movement, t)[0] for t in data[:, 0]])
    n = N_JOINTS
    return Trace(data[:, 0], data[:, 1:1 + n], data[:, 1 + n:1 + 2 * n], q0, movement.end)


def hand_path(trace: Trace, arm: ArmModel = ArmModel()) -> np.ndarray:
    """Hand positions at 60 Hz over 0..D."""
    return sampled_hand_path(trace.times, trace.q, trace.duration, arm.hand_position)


def impedance_contributions(trace: Trace, stiffness=STIFFNESS, arm: ArmModel = ArmModel()):
    """
    Contributions of the impedance eigenvectors over 0..D (Figure 8).

    Returns (joint-space contributions of 4 eigenmovements, task-space contributions of 3
    eigenvectors of Kp), each ascending by eigenvalue.
    """
    inside = trace.times <= trace.duration + 1e-12
    joint = contributions(eigenmovement_weights(trace.q0[inside], trace.q[inside], stiffness))
    jacobians = [arm.hand_jacobian(q) for q in trace.q[inside]]
    task = contributions(task_velocity_weights(jacobians, trace.dq[inside], stiffness))
    return joint, task


def search_job(job):
    """Worker job: a whole DIRECT-L search of one target (for whip_search.pool.Pool.run)."""
    runner = episode_runner()
    target, log_path = job
    result = TargetSearch(target=target, episodes=runner, log_path=log_path).run()
    return target, result


def load_search(log_path):
    """Read (evaluations, best params, best L*, hit) from an evaluation log."""
    _, records = read_log(log_path)
    best = min(records, key=lambda r: r['l_star'])
    return len(records), best['params'], best['l_star'], best['hit']


def sensitivity_job(job):
    """Worker job: the smallest deviation of one parameter, one way, that misses."""
    runner = episode_runner()
    target, params, index, upward = job
    xyz = target_position(target)

    def hits(value):
        trial = list(params)
        trial[index] = value
        return runner.run(Movement.from_params(trial), xyz).hit

    bound = UPPER_BOUNDS[index] if upward else LOWER_BOUNDS[index]
    return miss_deviation(hits, params[index], bound, SENSITIVITY_STEP[index],
                          SENSITIVITY_RESOLUTION)


def sensitivity_jobs(best_params: dict):
    return [(target, best_params[target], index, upward)
            for target in sorted(best_params) for index in range(9) for upward in (False, True)]
