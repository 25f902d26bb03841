"""Per-trial figures and the paper's Table 1, from plain numbers (no ROS).

Conventions: pixel errors are |image centre - point| in pixels; E_pos is the Euclidean
distance between pruner_tcp and the target pruning point, in millimetres in reports, taken
when the arm has come to rest after the stop (where the cut happens; docs/evaluation.md).
A trial that did not reach its target, or touched anything but the target branch with the
shear, counts as a failure at every tolerance.
"""
import dataclasses
import math

import numpy as np

# The paper's Table 1 (40 simulated trials in Gazebo).
PAPER_TABLE1 = {
    "total_trials": 40,
    "mean_pixel_error": 9.79,
    "std_pixel_error": 3.15,
    "mean_ee_error_mm": 4.28,
    "std_ee_error_mm": 1.36,
    "success_5mm": 77.77,
    "success_10mm": 100.0,
}

SUCCESS_TOLERANCES_MM = (5.0, 10.0)  # the paper's
REPORTED_TOLERANCES_MM = (2.0,) + SUCCESS_TOLERANCES_MM  # and the tighter one this stack aims at


@dataclasses.dataclass
class TrialMetrics:
    """The figures of one trial; NaN where a quantity could not be measured."""
    trial: int
    bag: str
    seed: int = 0
    target_id: int = 0
    control_law: str = ""
    tracker_backend: str = ""
    outcome: str = "UNKNOWN"
    reason: str = ""
    e_pos_mm: float = math.nan         # at rest after the stop: the headline
    e_pos_stop_mm: float = math.nan    # at the stop frame (REACHED)
    # At the cut (docs/evaluation.md, "The cut"): a servo with motion compensation cuts while
    # it follows the target, at the moment it states (cut_at "following"); otherwise the cut
    # waits for the arm to rest (cut_at "rest", the value e_pos_mm).
    e_pos_cut_mm: float = math.nan
    cut_at: str = ""
    # The angle between the shear's blade plane and the desired cut plane at rest (docs/
    # evaluation.md, "The cut plane"), in [0, 90] degrees.
    cut_plane_error_deg: float = math.nan
    rest_drift_mm: float = math.nan    # how far pruner_tcp moved from the stop frame to rest
    time_to_rest_s: float = math.nan   # from the stop frame to the rest frame
    initial_u: float = math.nan
    initial_v: float = math.nan
    initial_offset_px: float = math.nan
    final_pixel_error_tracked: float = math.nan
    final_pixel_error_true: float = math.nan
    mean_tracker_error: float = math.nan
    final_depth: float = math.nan
    duration_s: float = math.nan
    cycles: int = 0
    shear_contacts: int = 0                  # frames in which the shear touched the target's branch
    shear_penetration_mm: float = 0.0        # the deepest of those contacts
    collisions: str = ""                     # "link>object" of every forbidden contact ("" = none)
    # Occlusion (docs/evaluation.md, "Occlusion"), over the run's frames: those in which the
    # target was hidden from the camera (ground truth), those of them the tracker flagged
    # (reported it invisible), those in which it reported it invisible at all, that as a time,
    # and whether it was re-acquired after the last hidden frame ("yes" / "no"; "" = never hidden).
    occluded_frames: int = 0
    flagged_frames: int = 0
    lost_frames: int = 0
    time_lost_s: float = 0.0
    reacquired: str = ""

    @property
    def reached(self):
        return self.outcome == "REACHED"


def rest_index(speeds, rest_speed, rest_frames):
    """Index of the frame at which the arm has been at rest for rest_frames frames in a row
    (every |joint velocity| below rest_speed), scanning speeds (one per frame, from the stop
    on); None when it never is."""
    run = 0
    for index, speed in enumerate(speeds):
        run = run + 1 if speed < rest_speed else 0
        if run >= rest_frames:
            return index
    return None


def cut_plane_normal(axis, up, cut_angle):
    """The desired cut plane's unit normal for a branch along `axis`: the axis itself for a cut
    square to the branch (cut_angle 0), else the axis tilted by cut_angle [rad] toward `up`
    about the horizontal line across the branch (the cut face looks up by cut_angle); for a
    branch along `up` about up x unit x. The evaluation's own reading of docs/evaluation.md,
    written apart from the servo's."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    if cut_angle == 0.0:
        return a
    up = np.asarray(up, dtype=float)
    lifted = up - up.dot(a) * a  # the part of up across the branch
    if np.linalg.norm(lifted) < 1e-6:
        across = np.cross(up, [1.0, 0.0, 0.0])
        if np.linalg.norm(across) < 1e-6:
            across = np.array([0.0, 1.0, 0.0])
        lifted = np.cross(a, across / np.linalg.norm(across))
    lifted = lifted / np.linalg.norm(lifted)
    return math.cos(cut_angle) * a + math.sin(cut_angle) * lifted


def plane_angle_deg(normal_a, normal_b):
    """The angle between two planes given by their normals, in [0, 90] degrees (planes are
    unoriented)."""
    a = np.asarray(normal_a, dtype=float)
    b = np.asarray(normal_b, dtype=float)
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), abs(float(a.dot(b)))))


def classify_contacts(contacts, target_branch, shear_links):
    """(allowed, forbidden) of (robot link, world object, penetration) contacts: only a shear
    link touching the target's own branch is allowed (the cut)."""
    allowed, forbidden = [], []
    for contact in contacts:
        link, world_object, _ = contact
        (allowed if link in shear_links and world_object == target_branch
         else forbidden).append(contact)
    return allowed, forbidden


# A hidden target counts as re-acquired when the tracker reports it visible this close to its
# true projection after the last frame in which it was hidden [px].
REACQUIRED_PX = 3.0


@dataclasses.dataclass
class OcclusionFigures:
    occluded_frames: int = 0  # the target hidden from the camera
    flagged_frames: int = 0   # of those, reported invisible by the tracker
    lost_frames: int = 0      # reported invisible, hidden or not
    reacquired: str = ""      # "yes" / "no" after the last hidden frame; "" = never hidden


def occlusion_figures(frames):
    """OcclusionFigures of a run's frames, in order, each (hidden, reported_visible, error_px):
    hidden, the ground truth; reported_visible, the tracker's flag; error_px, its distance from
    the true projection (None when unknown). Re-acquired: reported visible within REACQUIRED_PX
    of the truth in some frame after the last hidden one."""
    figures = OcclusionFigures()
    last_hidden = None
    for index, (hidden, visible, _) in enumerate(frames):
        figures.occluded_frames += bool(hidden)
        figures.flagged_frames += bool(hidden and not visible)
        figures.lost_frames += not visible
        if hidden:
            last_hidden = index
    if last_hidden is not None:
        back = any(visible and error is not None and error <= REACQUIRED_PX
                   for _, visible, error in frames[last_hidden + 1:])
        figures.reacquired = "yes" if back else "no"
    return figures


def pixel_error(u, v, cx, cy):
    """|(cx - u, cy - v)|: the paper's E_pixel."""
    return math.hypot(cx - u, cy - v)


def project(point_in_camera, fx, fy, cx, cy):
    """Pinhole projection of a point in camera_color_optical_frame; None behind the camera."""
    x, y, z = point_in_camera
    if not z > 1e-9:
        return None
    return fx * x / z + cx, fy * y / z + cy


def _mean_std(values):
    values = np.asarray([v for v in values if np.isfinite(v)], dtype=float)
    if values.size == 0:
        return math.nan, math.nan
    return float(values.mean()), float(values.std(ddof=1)) if values.size > 1 else 0.0


def _percentile(values, q):
    values = [v for v in values if math.isfinite(v)]
    return float(np.percentile(values, q)) if values else math.nan


def _finite_max(values):
    return max((v for v in values if math.isfinite(v)), default=math.nan)


def summarize(trials):
    """The paper's Table 1 figures over a list of TrialMetrics.

    Mean/std pixel and EE errors are taken over the trials that reached their target (the
    paper's trials all did); success rates are over all trials.
    """
    reached = [t for t in trials if t.reached]
    mean_px, std_px = _mean_std(t.final_pixel_error_tracked for t in reached)
    mean_px_true, std_px_true = _mean_std(t.final_pixel_error_true for t in reached)
    mean_ee, std_ee = _mean_std(t.e_pos_mm for t in reached)
    mean_ee_stop, std_ee_stop = _mean_std(t.e_pos_stop_mm for t in reached)
    mean_ee_cut, std_ee_cut = _mean_std(t.e_pos_cut_mm for t in reached)
    summary = {
        "total_trials": len(trials),
        "reached": len(reached),
        "mean_pixel_error": mean_px,
        "std_pixel_error": std_px,
        "mean_pixel_error_true": mean_px_true,
        "std_pixel_error_true": std_px_true,
        "mean_ee_error_mm": mean_ee,
        "std_ee_error_mm": std_ee,
        "max_ee_error_mm": max((t.e_pos_mm for t in reached), default=math.nan),
        "p95_ee_error_mm": _percentile((t.e_pos_mm for t in reached), 95.0),
        "mean_ee_error_cut_mm": mean_ee_cut,
        "std_ee_error_cut_mm": std_ee_cut,
        "p95_ee_error_cut_mm": _percentile((t.e_pos_cut_mm for t in reached), 95.0),
        "cuts_while_following": sum(1 for t in reached if t.cut_at == "following"),
        "mean_ee_error_stop_mm": mean_ee_stop,
        "std_ee_error_stop_mm": std_ee_stop,
        "mean_cut_plane_error_deg": _mean_std(t.cut_plane_error_deg for t in reached)[0],
        "p95_cut_plane_error_deg": _percentile((t.cut_plane_error_deg for t in reached), 95.0),
        "max_cut_plane_error_deg": _finite_max(t.cut_plane_error_deg for t in reached),
        "mean_rest_drift_mm": _mean_std(t.rest_drift_mm for t in reached)[0],
        "max_rest_drift_mm": _finite_max(t.rest_drift_mm for t in reached),
        "collisions": sum(1 for t in trials if t.collisions),
        "trials_with_shear_contact": sum(1 for t in trials if t.shear_contacts),
        "mean_tracker_error": _mean_std(t.mean_tracker_error for t in trials)[0],
        "mean_duration_s": _mean_std(t.duration_s for t in reached)[0],
        "outcomes": {},
    }
    for tolerance in REPORTED_TOLERANCES_MM:
        hits = sum(1 for t in reached if t.e_pos_mm < tolerance)
        summary["success_%dmm" % tolerance] = 100.0 * hits / len(trials) if trials else math.nan
        hits = sum(1 for t in reached if t.e_pos_cut_mm < tolerance)
        summary["cut_success_%dmm" % tolerance] = (100.0 * hits / len(trials) if trials
                                                   else math.nan)
    for trial in trials:
        summary["outcomes"][trial.outcome] = summary["outcomes"].get(trial.outcome, 0) + 1
    occluded = [t for t in trials if t.occluded_frames]
    if occluded:  # an occlusion scenario
        summary["occluded_trials"] = len(occluded)
        summary["flagged_hidden_frames_pct"] = (
            100.0 * sum(t.flagged_frames for t in occluded)
            / sum(t.occluded_frames for t in occluded))
        summary["reacquired_pct"] = (100.0 * sum(1 for t in occluded if t.reacquired == "yes")
                                     / len(occluded))
        summary["mean_time_lost_s"] = _mean_std(t.time_lost_s for t in occluded)[0]
    return summary


def _cell(value, unit=""):
    if isinstance(value, float) and not math.isfinite(value):
        return "n/a"
    if isinstance(value, float):
        return "%.2f%s" % (value, unit)
    return "%s%s" % (value, unit)


def table1_markdown(columns):
    """The paper's Table 1 as Markdown; columns: ordered {title: summary dict}."""
    rows = [("Total trials", "total_trials", ""), ("Reached", "reached", ""),
            ("Mean pixel error (tracked)", "mean_pixel_error", " px"),
            ("Std pixel error (tracked)", "std_pixel_error", " px"),
            ("Mean pixel error (true)", "mean_pixel_error_true", " px"),
            ("Mean EE error (at rest)", "mean_ee_error_mm", " mm"),
            ("Std EE error (at rest)", "std_ee_error_mm", " mm"),
            ("Max EE error (at rest)", "max_ee_error_mm", " mm"),
            ("95th percentile EE error (at rest)", "p95_ee_error_mm", " mm"),
            ("Mean EE error (at the cut)", "mean_ee_error_cut_mm", " mm"),
            ("95th percentile EE error (at the cut)", "p95_ee_error_cut_mm", " mm"),
            ("Cuts while following the target", "cuts_while_following", ""),
            ("Mean EE error (stop frame)", "mean_ee_error_stop_mm", " mm"),
            ("Mean drift stop -> rest", "mean_rest_drift_mm", " mm"),
            ("Mean blade-plane error (at rest)", "mean_cut_plane_error_deg", " deg"),
            ("95th percentile blade-plane error", "p95_cut_plane_error_deg", " deg"),
            ("Collisions", "collisions", ""),
            ("Success rate (< 2 mm)", "success_2mm", " %"),
            ("Success rate (< 5 mm)", "success_5mm", " %"),
            ("Success rate (< 10 mm)", "success_10mm", " %"),
            ("Success rate at the cut (< 5 mm)", "cut_success_5mm", " %")]
    titles = list(columns)
    lines = ["| Metric | " + " | ".join(titles) + " |",
             "|---|" + "---|" * len(titles)]
    for label, key, unit in rows:
        cells = [_cell(columns[title].get(key, math.nan), unit) for title in titles]
        lines.append("| %s | %s |" % (label, " | ".join(cells)))
    return "\n".join(lines) + "\n"


def robustness_cell(summary):
    """One campaign as a robustness-table cell: reached, E_pos at the cut (mean, 95th
    percentile) and the share of trials cut within 5 mm; "" for no campaign."""
    if not summary:
        return ""
    mean = summary.get("mean_ee_error_cut_mm", math.nan)
    p95 = summary.get("p95_ee_error_cut_mm", math.nan)
    return "%d/%d · %s (p95 %s) · %s" % (
        summary["reached"], summary["total_trials"], _cell(mean, " mm"), _cell(p95, " mm"),
        _cell(summary.get("cut_success_5mm", math.nan), " %"))


def robustness_markdown(rows, columns):
    """The robustness table (docs/evaluation.md, "The robustness table"): rows, an ordered
    {scenario: {column: summary dict}}; columns, the column titles in order (a missing
    campaign gives an empty cell)."""
    lines = ["| Scenario | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
    for scenario, cells in rows.items():
        lines.append("| %s | %s |" % (scenario, " | ".join(robustness_cell(cells.get(column))
                                                           for column in columns)))
    lines.append("")
    lines.append("Each cell: trials that reached their target, E_pos at the cut (mean, 95th "
                 "percentile, over the trials that reached it) and the share of all trials cut "
                 "within 5 mm.")
    return "\n".join(lines) + "\n"
