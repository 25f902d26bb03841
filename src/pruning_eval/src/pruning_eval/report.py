"""Writes a campaign report from trial bags: Table 1, CSV, JSON, figures and a video.

Headless: matplotlib's Agg backend, OpenCV for overlays, imageio for the GIF.
"""
import csv
import dataclasses
import glob
import io
import json
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  (the backend must be chosen first)
import numpy as np  # noqa: E402
from tqdm import tqdm  # noqa: E402

from pruning_eval import bag_reader, metrics  # noqa: E402
from pruning_eval.results_store import write_atomically  # noqa: E402

IMAGE_SIZE = (640, 480)


def find_bags(path):
    """Every *.bag under path (a run folder, a bags folder or a single bag), sorted."""
    if os.path.isfile(path):
        return [path]
    return sorted(glob.glob(os.path.join(path, "**", "*.bag"), recursive=True))


def analyse_bags(bag_paths, progress=True):
    """([(TrialMetrics, TrialSeries)], [problem text]) — a bad bag never stops the rest."""
    analysed, problems = [], []
    for index, path in enumerate(tqdm(bag_paths, desc="analysing bags", unit="bag",
                                      disable=not progress)):
        try:
            analysed.append(bag_reader.analyse_bag(path, trial_index=index))
        except bag_reader.BagProblem as problem:
            text = str(problem)
            problems.append(text if path in text else "%s: %s" % (path, text))
        except Exception as error:
            # A bug in the analysis of one odd bag must not lose the report of the others.
            problems.append("%s: analysis failed: %s: %s" % (path, type(error).__name__, error))
    return analysed, problems


def in_trial_order(analysed):
    """The analysed bags sorted by trial index (stable: bags of one index keep their path
    order): a folder of shards (docs/evaluation.md, "Shards") gives its rows in the order of
    the campaign run in one go."""
    return sorted(analysed, key=lambda item: item[0].trial)


def _finite(values):
    return [v for v in values if isinstance(v, (int, float)) and math.isfinite(v)]


def write_csv(trials, path):
    fields = [field.name for field in dataclasses.fields(metrics.TrialMetrics)]
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    writer.writerows({name: getattr(trial, name) for name in fields} for trial in trials)
    write_atomically(path, text.getvalue())


def plot_initial_positions(trials, path):
    """The paper's Fig. 4: initial pixel positions coloured by the final EE error."""
    figure, axis = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    axis.set_xlim(0, IMAGE_SIZE[0])
    axis.set_ylim(IMAGE_SIZE[1], 0)
    axis.set_aspect("equal")
    reached = [t for t in trials if t.reached and math.isfinite(t.e_pos_mm)]
    if reached:
        scatter = axis.scatter([t.initial_u for t in reached], [t.initial_v for t in reached],
                               c=[t.e_pos_mm for t in reached], cmap="viridis", s=40,
                               edgecolors="k")
        figure.colorbar(scatter, ax=axis, label="final EE error [mm]")
    failed = [t for t in trials if not (t.reached and math.isfinite(t.e_pos_mm))]
    if failed:
        axis.scatter([t.initial_u for t in failed], [t.initial_v for t in failed], marker="x",
                     c="red", s=60, label="not reached")
        axis.legend(loc="lower right")
    axis.plot(IMAGE_SIZE[0] / 2, IMAGE_SIZE[1] / 2, "+", color="black", markersize=14)
    axis.set_xlabel("u [px]")
    axis.set_ylabel("v [px]")
    axis.set_title("Initial target positions, coloured by final EE error")
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def plot_error_histogram(trials, path):
    """The paper's Fig. 5: EE error distribution with the 5 and 10 mm thresholds."""
    errors = _finite(t.e_pos_mm for t in trials if t.reached)
    figure, axis = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    upper = max([12.0] + errors)
    axis.hist(errors, bins=np.linspace(0.0, upper, 25), color="#4477aa", edgecolor="black")
    for tolerance, style in zip(metrics.SUCCESS_TOLERANCES_MM, ("--", ":")):
        axis.axvline(tolerance, color="red", linestyle=style, label="%g mm" % tolerance)
    axis.set_xlabel("end-effector error E_pos [mm]")
    axis.set_ylabel("trials")
    axis.legend()
    axis.set_title("End-effector positioning error")
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def plot_time_series(analysed, path):
    """Pixel error and depth against time for every trial."""
    figure, (top, bottom) = plt.subplots(2, 1, figsize=(7.0, 6.0), dpi=100, sharex=True)
    for trial, series in analysed:
        top.plot(series.time, series.pixel_error, linewidth=0.8)
        bottom.plot(series.time, series.depth, linewidth=0.8)
    top.set_ylabel("pixel error [px]")
    bottom.set_ylabel("depth at target [m]")
    bottom.set_xlabel("time since start [s]")
    bottom.axhline(0.20, color="red", linestyle="--", label="stop depth 0.20 m")
    bottom.legend()
    top.set_title("Pixel error and depth during the approach")
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)


def write_camera_video(trial, series, path, max_frames=120):
    """A GIF of the trial's camera preview with the tracked point and statistics overlaid."""
    import cv2
    import imageio

    frames = []
    stamps = sorted(series.tracked)
    step = max(1, len(series.previews) // max_frames)
    for stamp, jpeg in series.previews[::step]:
        image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        if image is None:
            continue
        image = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
        scale_x = image.shape[1] / float(IMAGE_SIZE[0])
        scale_y = image.shape[0] / float(IMAGE_SIZE[1])
        centre = (int(image.shape[1] / 2), int(image.shape[0] / 2))
        cv2.drawMarker(image, centre, (255, 255, 255), cv2.MARKER_CROSS, 16, 1)
        nearest = min(stamps, key=lambda s: abs(s - stamp)) if stamps else None
        text = "t=%.2fs" % (stamp - (series.previews[0][0] if series.previews else 0.0))
        if nearest is not None and abs(nearest - stamp) < 0.1:
            u, v, visible = series.tracked[nearest]
            colour = (0, 255, 0) if visible else (255, 0, 0)
            cv2.circle(image, (int(round(u * scale_x)), int(round(v * scale_y))), 6, colour, 2)
            text += "  err=%.1fpx" % math.hypot(u - IMAGE_SIZE[0] / 2, v - IMAGE_SIZE[1] / 2)
        cv2.putText(image, text, (8, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 0), 1)
        frames.append(image)
    if not frames:
        return False
    imageio.mimsave(path, frames, duration=0.1)
    return True


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {key: _json_safe(item) for key, item in value.items()}
    return value


def write_report(run_path, out_dir=None, progress=True, title="Campaign"):
    """Analyses every bag under run_path and writes the report; returns the summary dict."""
    out_dir = out_dir or os.path.join(
        run_path if os.path.isdir(run_path) else os.path.dirname(run_path), "report")
    os.makedirs(out_dir, exist_ok=True)
    bags = find_bags(run_path)
    analysed, problems = analyse_bags(bags, progress=progress)
    analysed = in_trial_order(analysed)
    trials = [trial for trial, _ in analysed]
    summary = metrics.summarize(trials)
    summary["bags_found"] = len(bags)
    summary["bags_skipped"] = problems
    summary["tf_gaps"] = sum(series.tf_gaps for _, series in analysed)
    write_csv(trials, os.path.join(out_dir, "trials.csv"))
    write_atomically(os.path.join(out_dir, "summary.json"),
                     json.dumps(_json_safe(summary), indent=2, sort_keys=True) + "\n")
    figures = {}
    if trials:
        figures["initial_positions"] = "initial_positions.png"
        plot_initial_positions(trials, os.path.join(out_dir, figures["initial_positions"]))
        figures["ee_error_histogram"] = "ee_error_histogram.png"
        plot_error_histogram(trials, os.path.join(out_dir, figures["ee_error_histogram"]))
        figures["time_series"] = "error_depth_vs_time.png"
        plot_time_series(analysed, os.path.join(out_dir, figures["time_series"]))
        # The video shows the trial with the median EE error: a typical run, not the best.
        ordered = sorted(analysed, key=lambda item: (not math.isfinite(item[0].e_pos_mm),
                                                     item[0].e_pos_mm))
        trial, series = ordered[len(ordered) // 2]
        if write_camera_video(trial, series, os.path.join(out_dir, "camera_view.gif")):
            figures["camera_view"] = "camera_view.gif"
    lines = ["# %s report" % title, "",
             "%d bags found, %d analysed, %d skipped." % (len(bags), len(trials), len(problems)),
             "",
             "## Table 1 (paper's metrics)", "",
             metrics.table1_markdown({title: summary, "Paper (Gazebo)": metrics.PAPER_TABLE1}),
             "Pixel errors are final |image centre - point| at the stop frame; EE error is "
             "|pruner_tcp - target| from the simulator's ground truth, taken when the arm has "
             "come to rest after the stop (the stop frame's value and the drift between them "
             "beside it). The EE error at the cut is taken where the cut happens: with motion "
             "compensation at the moment the servo states (it follows the target until its "
             "shear has closed), otherwise at rest (the same value). A contact of the arm, "
             "camera or shear with anything but the target's branch fails a trial (COLLISION). "
             "Means over trials that reached their target; success rates over all trials.", "",
             "The shear touched the target's branch in %d trials; %d joint states of the runs "
             "have no /tf from robot_state_publisher (the figures do not use /tf)."
             % (summary["trials_with_shear_contact"], summary["tf_gaps"]), ""]
    if "occluded_trials" in summary:
        lines += ["Occlusion: the target was hidden in %d trials; the tracker reported %.1f %% "
                  "of the hidden frames as invisible and re-acquired the target (within %.0f px "
                  "of its true projection) after the occlusion in %.1f %% of those trials; it "
                  "reported the target invisible for %.2f s per occluded trial on average."
                  % (summary["occluded_trials"], summary["flagged_hidden_frames_pct"],
                     metrics.REACQUIRED_PX, summary["reacquired_pct"],
                     summary["mean_time_lost_s"]), ""]
    if summary["outcomes"]:
        lines += ["Outcomes: " + ", ".join("%s %d" % item
                                           for item in sorted(summary["outcomes"].items())), ""]
    if problems:
        lines += ["## Skipped bags", ""] + ["- " + problem for problem in problems] + [""]
    if figures:
        lines += ["## Figures", ""] + ["- [%s](%s)" % item for item in figures.items()] + [""]
    write_atomically(os.path.join(out_dir, "report.md"), "\n".join(lines))
    return summary
