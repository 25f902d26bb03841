"""The retreat after a cut: the approach's joint path backwards, thinned, within the joints'
speed (docs/evaluation.md, "Several cuts")."""
import numpy as np
import pytest

from pruning_eval.retreat import retreat_trajectory

LIMITS = [3.14] * 6


def approach(n=200, seed=1):
    """A smooth approach of n joint samples from the view pose."""
    rng = np.random.default_rng(seed)
    view = rng.uniform(-1, 1, 6)
    s = np.linspace(0, 1, n)[:, None]
    return view + 0.4 * np.sin(2.5 * s) * rng.uniform(-1, 1, 6)


def test_it_runs_the_approach_backwards_from_the_cut_to_the_view_pose():
    path = approach()
    trajectory = retreat_trajectory(path, LIMITS)
    times = [t for t, _, _ in trajectory]
    assert times[0] == 0.0 and all(b > a for a, b in zip(times, times[1:]))
    np.testing.assert_array_equal(trajectory[0][1], path[-1])
    np.testing.assert_array_equal(trajectory[-1][1], path[0])
    np.testing.assert_array_equal(trajectory[0][2], np.zeros(6))
    np.testing.assert_array_equal(trajectory[-1][2], np.zeros(6))
    # Every waypoint is a sample of the approach (no shortcut through unchecked space).
    for _, q, _ in trajectory:
        assert np.min(np.max(np.abs(path - q), axis=1)) == 0.0


def test_no_joint_goes_faster_than_its_share_of_the_limit_and_the_ends_ease():
    path = approach()
    trajectory = retreat_trajectory(path, LIMITS, speed_fraction=0.3)
    speeds = []
    for (t0, q0, _), (t1, q1, _) in zip(trajectory, trajectory[1:]):
        speeds.append(np.max(np.abs(q1 - q0)) / (t1 - t0))
    assert max(speeds) <= 0.3 * 3.14 + 1e-9
    assert speeds[0] < 0.5 * max(speeds) and speeds[-1] < 0.5 * max(speeds)
    for _, _, v in trajectory:
        assert np.max(np.abs(v)) <= 0.3 * 3.14 + 1e-9


def test_samples_closer_than_min_step_are_dropped():
    path = approach(n=2000)
    trajectory = retreat_trajectory(path, LIMITS, min_step=0.02)
    assert len(trajectory) < 200
    steps = [np.max(np.abs(b[1] - a[1])) for a, b in zip(trajectory, trajectory[1:])]
    assert min(steps[:-1]) >= 0.02


def test_an_arm_that_never_moved_stays():
    trajectory = retreat_trajectory([np.zeros(6)] * 5, LIMITS)
    assert len(trajectory) == 1 and trajectory[0][0] == 0.0


@pytest.mark.parametrize("path, limits, fraction", [
    ([], LIMITS, 0.3), ([[0.0] * 5], LIMITS, 0.3), ([[0.0] * 6], LIMITS, 0.0),
    ([[0.0] * 6], [0.0] * 6, 0.3)])
def test_bad_arguments_are_refused(path, limits, fraction):
    with pytest.raises(ValueError):
        retreat_trajectory(path, limits, speed_fraction=fraction)
