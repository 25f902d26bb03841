"""The same campaign command gives byte-identical per-trial results, run after run, also with
the machine loaded (docs/evaluation.md, "Identical reruns"): a 3-trial campaign is run in one
go, then again as three shards side by side (run_campaign.sh shard:=i/3) beside two CPU hogs,
and the merged trials.csv (analyze_bags) must be the same bytes. Every
figure comes from the simulator's per-frame ground truth (no /tf lookup), the lockstep makes
the motion independent of timing, and each trial starts at its own simulated time.
A campaign interrupted (Ctrl-C) in the middle of a trial records nothing of that trial and,
started again, resumes to the same report. A run in which the simulator did not wait for some
frame's answer (its lockstep_timeout ran out) is run again and, missed again, is no result."""
import csv
import io
import json
import os
import signal
import subprocess
import sys
import time

import pytest

WORKSPACE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ENV = dict(os.environ, PATH="/usr/bin:/bin:" + os.environ.get("PATH", ""),
           ROS_MASTER_URI="http://127.0.0.1:11399", ROS_IP="127.0.0.1")
needs_sourced_workspace = pytest.mark.skipif(
    not os.environ.get("ROS_PACKAGE_PATH"),
    reason="source devel/setup.bash first (run_tests.sh does)")


def campaign_command(run_dir, trials=3, *args):
    return ["roslaunch", "-p", "11399", os.path.join(WORKSPACE, "launch", "campaign.launch"),
            "run_dir:=%s" % run_dir, "trials:=%d" % trials] + list(args)


def run_campaign(run_dir):
    result = subprocess.run(campaign_command(run_dir), env=ENV, capture_output=True, text=True,
                            timeout=400)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    with open(os.path.join(run_dir, "report", "trials.csv")) as stream:
        return stream.read()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """trials.csv of the 3-trial campaign run once on an idle machine."""
    return run_campaign(str(tmp_path_factory.mktemp("reference")))


@needs_sourced_workspace
def test_a_campaign_interrupted_mid_trial_reruns_that_trial_on_resume(reference, tmp_path):
    run_dir = tmp_path / "interrupted"
    trials, bags = run_dir / "trials", run_dir / "bags"
    # Its own session, so that the SIGINT goes to the whole group, as Ctrl-C in a terminal does.
    launch = subprocess.Popen(campaign_command(str(run_dir)), env=ENV, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.time() + 300
        while time.time() < deadline and not ((trials / "trial_000.json").exists()
                                              and (bags / "trial_001.bag.active").exists()):
            time.sleep(0.05)
        assert (bags / "trial_001.bag.active").exists(), "trial 1 never started recording"
        time.sleep(1.0)  # in the middle of trial 1
        os.killpg(launch.pid, signal.SIGINT)
        launch.wait(timeout=60)
    finally:
        if launch.poll() is None:
            os.killpg(launch.pid, signal.SIGKILL)
    assert (trials / "trial_000.json").exists()
    assert not (trials / "trial_001.json").exists(), (
        "the interrupted trial was recorded as a result")
    assert not (bags / "trial_001.bag").exists() and not (bags / "trial_001.bag.active").exists()
    assert not (run_dir / "report" / "trials.csv").exists()
    assert run_campaign(str(run_dir)) == reference


@needs_sourced_workspace
def test_selection_only_lists_the_worlds_and_targets_that_a_campaign_runs_on(reference, tmp_path):
    # selection_only:=true chooses as a run chooses (the same resets, views and fallback
    # seeds) and runs nothing: its rows are the reference campaign's seed, target and start
    # pixel, to the bit.
    run_dir = tmp_path / "selection"
    result = subprocess.run(campaign_command(str(run_dir), 3, "selection_only:=true"), env=ENV,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    columns = ("trial", "seed", "target_id", "initial_u", "initial_v")
    with open(run_dir / "selection.csv") as stream:
        listed = [tuple(row[c] for c in columns) for row in csv.DictReader(stream)]
    ran = [tuple(row[c] for c in columns) for row in csv.DictReader(io.StringIO(reference))]
    assert len(listed) == 3 and all(float(a) == float(b) for x, y in zip(listed, ran)
                                    for a, b in zip(x, y)), (listed, ran)
    assert not (run_dir / "bags").exists() or not os.listdir(run_dir / "bags")
    assert not (run_dir / "report").exists()


@needs_sourced_workspace
def test_a_run_whose_frames_went_on_without_their_answer_is_run_again_then_no_result(tmp_path):
    # A simulator that waits 0.1 ms for each answer goes on without nearly all of them (and
    # the run, out of step, need not last: 4 s simulated at most).
    run_dir = tmp_path / "impatient"
    result = subprocess.run(campaign_command(str(run_dir), 1, "lockstep_timeout:=0.0001",
                                             "lockstep_retries:=1", "trial_timeout:=4.0"),
                            env=ENV, capture_output=True, text=True, timeout=400)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    with open(run_dir / "trials" / "trial_000.json") as stream:
        record = json.load(stream)
    assert record["attempts"] == 2 and record["lockstep_missed"] > 0, record
    # The rerun ran (at its own, later time: the clock never runs back), not refused.
    assert "refused" not in record["reason"], record
    assert record["e_pos_mm"] is None and "without the servo's answer" in record["analysis_problem"]
    summary = json.loads((run_dir / "report" / "summary.json").read_text())
    assert summary["total_trials"] == 0 and len(summary["bags_skipped"]) == 1, summary
    assert "running it again (attempt 2 of 2)" in result.stdout + result.stderr


@needs_sourced_workspace
def test_three_shards_beside_cpu_hogs_merge_into_the_campaign_run_in_one_go(reference, workspace):
    # The rerun under load: three shards side by side (each trial in a campaign of its own) and
    # two CPU hogs on the 2 cores.
    rows = list(csv.DictReader(io.StringIO(reference)))
    assert len(rows) == 3 and all(row["outcome"] == "REACHED" for row in rows), reference
    env = dict(ENV, ROS_MASTER_URI="http://127.0.0.1:11430")  # the shards: ports 11431-11433
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        shards = [subprocess.Popen([str(workspace / "run_campaign.sh"), "sharded", "trials:=3",
                                    "shard:=%d/3" % i], env=env, stdout=subprocess.PIPE,
                                   stderr=subprocess.STDOUT, text=True) for i in range(3)]
        outputs = [shard.communicate(timeout=900)[0] for shard in shards]
    finally:
        for hog in hogs:
            hog.kill()
    for shard, output in zip(shards, outputs):
        assert shard.returncode == 0, output[-3000:]
    run = workspace / "results" / "sharded"
    assert sorted(p.name for p in run.iterdir()) == ["shard_0_of_3", "shard_1_of_3",
                                                     "shard_2_of_3"]
    assert "shard_1_of_3 (ROS master port 11432)" in outputs[1], outputs[1][-2000:]
    analyze_bags = os.path.join(WORKSPACE, "devel", "lib", "pruning_eval", "analyze_bags")
    merge = subprocess.run([sys.executable, analyze_bags, str(run), "--no-progress"], env=ENV,
                           capture_output=True, text=True, timeout=300)
    assert merge.returncode == 0, merge.stderr[-2000:]
    assert (run / "report" / "trials.csv").read_text() == reference
