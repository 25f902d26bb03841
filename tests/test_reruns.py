"""The same campaign command gives the same per-trial results, run after run, also with the
machine loaded (docs/controller.md, "Determinism"): a 2-trial campaign is run twice, the
second time beside two CPU hogs. What the servo and the tracker did (outcome, cycles, times,
the tracked pixel, the stop depth, the target chosen) must be byte-identical. The figures
computed from /tf at a frame (the EE error, the true pixel error, the tracker's error) may
differ by measurement noise: robot_state_publisher (its joint_states queue holds one message)
drops a few transforms on a loaded machine, and the analysis then interpolates over the gap
(measured: 0.024 mm of EE error on one trial)."""
import csv
import math
import os
import subprocess
import sys

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PATH="/usr/bin:/bin:" + os.environ.get("PATH", ""),
           ROS_MASTER_URI="http://127.0.0.1:11399", ROS_IP="127.0.0.1")
needs_sourced_workspace = pytest.mark.skipif(not os.environ.get("ROS_PACKAGE_PATH"),
                                             reason="source devel/setup.bash first (run_tests.sh does)")
IDENTICAL = ("trial", "seed", "target_id", "control_law", "tracker_backend", "outcome", "reason",
             "initial_u", "initial_v", "initial_offset_px", "final_pixel_error_tracked",
             "final_depth", "duration_s", "cycles")
FROM_TF = {"e_pos_mm": 0.1, "final_pixel_error_true": 0.5, "mean_tracker_error": 0.5}  # tolerances


def run_campaign(run_dir):
    result = subprocess.run(
        ["roslaunch", "-p", "11399", os.path.join(WORKSPACE, "launch", "campaign.launch"),
         "run_dir:=%s" % run_dir, "trials:=2"],
        env=ENV, capture_output=True, text=True, timeout=400)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    with open(os.path.join(run_dir, "report", "trials.csv")) as stream:
        return list(csv.DictReader(stream))


@needs_sourced_workspace
def test_a_campaign_rerun_under_load_gives_identical_trials(tmp_path):
    first = run_campaign(str(tmp_path / "first"))
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        second = run_campaign(str(tmp_path / "second"))
    finally:
        for hog in hogs:
            hog.kill()
    assert len(first) == 2 and all(row["outcome"] == "REACHED" for row in first), first
    assert len(second) == len(first)
    for a, b in zip(first, second):
        assert {key: a[key] for key in IDENTICAL} == {key: b[key] for key in IDENTICAL}
        for key, tolerance in FROM_TF.items():
            assert math.isclose(float(a[key]), float(b[key]), abs_tol=tolerance), (key, a[key], b[key])
