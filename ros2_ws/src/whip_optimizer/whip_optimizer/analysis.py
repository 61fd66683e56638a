"""Analyses of the study's Methods, on plain arrays (no ROS)."""
import numpy as np


def fit_plane(points):
    """Best-fit plane of 3D points: (centroid, unit normal, PSD).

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
