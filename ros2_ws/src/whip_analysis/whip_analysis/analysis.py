"""Analyses of the study's Methods, on plain arrays (no ROS)."""
import numpy as np

HAND_PATH_RATE = 60.0      # Hz, as the study sampled the hand path


def fit_plane(points):
    """
    Best-fit plane of 3D points: (centroid, unit normal, PSD).

    The normal is the eigenvector of the points' covariance with the smallest eigenvalue;
    PSD (planar surface deviation) is the RMS distance of the points to the plane.
    """
    points = np.asarray(points, dtype=float)
    centroid = points.mean(axis=0)
    offsets = points - centroid
    _, vectors = np.linalg.eigh(offsets.T @ offsets / len(points))
    normal = vectors[:, 0]
    if normal[np.argmax(np.abs(normal))] < 0:
        normal = -normal                         # a sign convention, for stable reports
    psd = float(np.sqrt(np.mean((offsets @ normal) ** 2)))
    return centroid, normal, psd


def resample(times, values, rate_hz: float, start: float = None, stop: float = None):
    """Values at `rate_hz` between start and stop, linearly interpolated per column."""
    times = np.asarray(times, dtype=float)
    values = np.asarray(values, dtype=float)
    start = times[0] if start is None else start
    stop = times[-1] if stop is None else stop
    grid = np.arange(start, stop + 1e-12, 1.0 / rate_hz)
    return grid, np.column_stack([np.interp(grid, times, values[:, j])
                                  for j in range(values.shape[1])])


def sampled_hand_path(times, joint_angles, duration: float, hand_position):
    """
    Hand positions at HAND_PATH_RATE over 0..duration.

    From joint angles sampled at `times` (interpolated) and the arm's `hand_position(q)`.
    """
    _, q = resample(times, joint_angles, HAND_PATH_RATE, 0.0, duration)
    return np.array([hand_position(row) for row in q])


def ascending_eigen(matrix):
    """Eigenvalues (ascending) and orthonormal eigenvectors (columns) of a symmetric matrix."""
    values, vectors = np.linalg.eigh(np.asarray(matrix, dtype=float))
    return values, vectors


def contributions(weights) -> np.ndarray:
    """Root of the summed squared weights per eigenvector (the paper's 'contribution')."""
    return np.sqrt(np.sum(np.asarray(weights, dtype=float) ** 2, axis=0))


def eigenmovement_weights(virtual, actual, stiffness) -> np.ndarray:
    """Weights w(t) of q0(t) - q(t) on the eigenvectors of Kq (Equation 6), one row a sample."""
    _, vectors = ascending_eigen(stiffness)
    return (np.asarray(virtual, dtype=float) - np.asarray(actual, dtype=float)) @ vectors


def task_stiffness(jacobian, stiffness) -> np.ndarray:
    """Kp = (J Kq^-1 J^T)^-1 at the hand (Equation 7; kinematic stiffness neglected)."""
    jacobian = np.asarray(jacobian, dtype=float)
    compliance = np.linalg.solve(np.asarray(stiffness, dtype=float), jacobian.T)
    return np.linalg.inv(jacobian @ compliance)


def task_velocity_weights(jacobians, joint_rates, stiffness) -> np.ndarray:
    """Weights of the hand velocity J dq on the eigenvectors of Kp, sample by sample."""
    rows = []
    for jacobian, rate in zip(jacobians, joint_rates):
        _, vectors = ascending_eigen(task_stiffness(jacobian, stiffness))
        rows.append(vectors.T @ (np.asarray(jacobian) @ np.asarray(rate)))
    return np.array(rows)


def miss_deviation(hits, value: float, bound: float, step: float, resolution: float):
    """
    Smallest |deviation| from `value` toward `bound` at which `hits(x)` turns False.

    Walks out in doubling steps (step, 2 step, 4 step ...) to the first miss, then bisects
    between the last hit and it to `resolution`; a miss region narrower than the walk's
    stride can be stepped over. Returns None if no miss is found up to the bound.
    """
    direction = 1.0 if bound >= value else -1.0
    span = abs(bound - value)
    inside, trial = 0.0, step
    while True:
        trial = min(trial, span)
        if not hits(value + direction * trial):
            outside = trial
            break
        inside = trial
        if trial >= span:
            return None
        trial *= 2
    while outside - inside > resolution:
        middle = (inside + outside) / 2
        if hits(value + direction * middle):
            inside = middle
        else:
            outside = middle
    return outside
