"""The retreat after a cut (docs/evaluation.md, "Several cuts"), without ROS: the arm goes back
to the view pose along the joint path its approach took, backwards.

That path is known to be free: the arm flew it on the way in touching nothing but the target's
branch, and the cut has only taken geometry away. A straight joint-space move to the view pose
would sweep the arm through places the approach never checked. The path is thinned (points
closer than min_step to the last kept one are dropped, the ends kept) and timed so that no
joint exceeds speed_fraction of its velocity limit on any segment, easing in and out over the
first and last segments, with velocities at the waypoints (central differences, zero at the
ends) so that a controller interpolates cubic segments through them, as the UR driver's
trajectory controller does.
"""

import numpy as np


def retreat_trajectory(approach_path, max_velocity, speed_fraction=0.3, min_step=0.01,
                       ease_segments=3):
    """[(time_from_start, positions, velocities)] from the end of approach_path (the arm where
    it cut) back to its start (the view pose).

    approach_path: the joint positions of the approach, view pose first [rad]; max_velocity:
    per joint [rad/s]; speed_fraction in (0, 1]; min_step [rad, max over the joints]."""
    path = np.asarray(approach_path, dtype=float)
    limits = np.asarray(max_velocity, dtype=float)
    if path.ndim != 2 or len(path) < 1 or path.shape[1] != limits.shape[0]:
        raise ValueError("approach_path must be a list of joint vectors of %d joints"
                         % limits.shape[0])
    if not (0.0 < speed_fraction <= 1.0) or not np.all(limits > 0) or min_step <= 0:
        raise ValueError("speed_fraction in (0, 1], positive velocity limits and min_step")
    backwards = path[::-1]
    kept = [backwards[0]]
    for q in backwards[1:-1]:
        if np.max(np.abs(q - kept[-1])) >= min_step:
            kept.append(q)
    view = backwards[-1]  # the retreat ends at the view pose itself
    if np.max(np.abs(view - kept[-1])) >= min_step:
        kept.append(view)
    elif len(kept) > 1:
        kept[-1] = view
    elif np.any(view != kept[-1]):
        kept.append(view)
    points = np.array(kept)
    if len(points) == 1:
        return [(0.0, points[0], np.zeros_like(points[0]))]
    speed = speed_fraction * limits
    durations = []
    for k in range(len(points) - 1):
        duration = float(np.max(np.abs(points[k + 1] - points[k]) / speed))
        # Easing: the first and last segments at a third, two thirds, ... of the speed.
        from_end = min(k, len(points) - 2 - k)
        if from_end < ease_segments:
            duration *= (ease_segments + 1.0) / (from_end + 1.0)
        durations.append(max(duration, 1e-3))
    times = np.concatenate([[0.0], np.cumsum(durations)])
    velocities = np.zeros_like(points)
    for k in range(1, len(points) - 1):
        velocities[k] = (points[k + 1] - points[k - 1]) / (times[k + 1] - times[k - 1])
    return [(float(t), q, v) for t, q, v in zip(times, points, velocities)]
