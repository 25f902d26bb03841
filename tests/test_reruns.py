"""The same campaign command gives the same per-trial results, run after run, also with the
machine loaded (docs/controller.md, "Determinism"): a 2-trial campaign is run twice, the
second time beside two CPU hogs, and its trials.csv must be byte-identical but for the bag
paths (which name the run folder) and mean_tracker_error: that one is computed from /tf at
every frame, and robot_state_publisher (its joint_states queue holds one message) drops a few
transforms on a loaded machine (7 of 200 in one trial), so it may differ in the last digits."""
import csv
import os
import subprocess
import sys

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PATH="/usr/bin:/bin:" + os.environ.get("PATH", ""),
           ROS_MASTER_URI="http://127.0.0.1:11399", ROS_IP="127.0.0.1")
needs_sourced_workspace = pytest.mark.skipif(not os.environ.get("ROS_PACKAGE_PATH"),
                                             reason="source devel/setup.bash first (run_tests.sh does)")


def run_campaign(run_dir):
    result = subprocess.run(
        ["roslaunch", "-p", "11399", os.path.join(WORKSPACE, "launch", "campaign.launch"),
         "run_dir:=%s" % run_dir, "trials:=2"],
        env=ENV, capture_output=True, text=True, timeout=400)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    with open(os.path.join(run_dir, "report", "trials.csv")) as stream:
        rows = list(csv.DictReader(stream))
    for row in rows:
        del row["bag"], row["mean_tracker_error"]
    return rows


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
    assert second == first
