"""The analyses on constructed inputs, the sensitivity search on a stand-in, the workers."""
import numpy as np
import pytest
from whip_analysis.analysis import (
    ascending_eigen,
    contributions,
    eigenmovement_weights,
    fit_plane,
    miss_deviation,
    task_stiffness,
    task_velocity_weights,
)
from whip_analysis.paper import hand_path, impedance_contributions, trace_episode
from whip_common.study import TABLE1
from whip_search.episode import EpisodeRunner


def test_a_planar_path_has_zero_psd_and_the_plane_normal():
    rng = np.random.default_rng(0)
    normal = np.array([1.0, 2.0, -2.0]) / 3.0
    u = np.cross(normal, [0.0, 0.0, 1.0])
    u /= np.linalg.norm(u)
    v = np.cross(normal, u)
    a, b = rng.uniform(-1, 1, (2, 50))
    points = np.array([0.3, -0.2, 0.1]) + np.outer(a, u) + np.outer(b, v)
    centroid, fitted, psd = fit_plane(points)
    assert psd == pytest.approx(0.0, abs=1e-12)
    assert abs(fitted @ normal) == pytest.approx(1.0, abs=1e-12)
    assert centroid == pytest.approx(points.mean(axis=0))


def test_psd_is_the_rms_distance_to_the_plane():
    points = np.array([[0.0, 0.0, 0.1], [1.0, 0.0, -0.1], [0.0, 1.0, -0.1], [1.0, 1.0, 0.1]])
    _, normal, psd = fit_plane(points)
    assert abs(normal[2]) == pytest.approx(1.0) and psd == pytest.approx(0.1)


def test_eigen_contributions_of_a_known_stiffness():
    stiffness = np.diag([4.0, 1.0, 3.0, 2.0])          # ascending: axes 2, 4, 3, 1
    values, vectors = ascending_eigen(stiffness)
    assert values.tolist() == [1.0, 2.0, 3.0, 4.0]
    t = np.linspace(0, 1, 11)
    virtual = np.column_stack([0 * t, 3 * t, 0 * t, 4 * t])   # q0 - q on axes 2 and 4 only
    weights = eigenmovement_weights(virtual, np.zeros_like(virtual), stiffness)
    assert np.abs(weights).max(axis=0) == pytest.approx([3.0, 4.0, 0.0, 0.0])
    assert contributions(weights) == pytest.approx([3 * np.sqrt(np.sum(t ** 2)),
                                                    4 * np.sqrt(np.sum(t ** 2)), 0.0, 0.0])


def test_task_stiffness_of_a_known_jacobian():
    jacobian = np.hstack([np.eye(3), np.zeros((3, 1))])
    stiffness = np.diag([2.0, 5.0, 7.0, 11.0])
    assert task_stiffness(jacobian, stiffness) == pytest.approx(np.diag([2.0, 5.0, 7.0]))
    weights = task_velocity_weights([jacobian], [[0.0, 0.0, 1.5, 9.0]], stiffness)
    assert np.abs(weights[0]) == pytest.approx([0.0, 0.0, 1.5])   # along the stiffest axis


@pytest.mark.parametrize('value, bound, expected', [
    (0.30, 1.0, 0.1237), (0.30, -1.0, 0.1237), (0.30, 0.35, None), (0.25, 1.0, 0.1737)])
def test_sensitivity_search_finds_a_known_interval(value, bound, expected):
    calls = []

    def hits(x):
        calls.append(x)
        return abs(x - 0.3) < 0.1237

    found = miss_deviation(hits, value, bound, step=0.02, resolution=1e-3)
    if expected is None:
        assert found is None
    else:
        assert expected <= found <= expected + 1e-3
        assert len(calls) < 20


def test_table1_row3_hand_path_is_as_planar_as_the_paper_says():
    runner = EpisodeRunner()
    trace = trace_episode(runner, TABLE1[3], 3)
    _, _, psd = fit_plane(hand_path(trace))
    assert round(psd, 3) == 0.039                          # Table 2, target 3
    joint, task = impedance_contributions(trace)
    assert np.argmax(joint) == 0 and np.argmax(task) == 0  # Figure 8: v1 dominates
