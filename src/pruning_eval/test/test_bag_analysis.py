"""The headless analysis recomputes known figures from a bag the test writes itself."""
import json
import math
import os
import sys

import numpy as np
import pytest
import rosbag
import rospy
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import CameraInfo

from pruning_eval import bag_reader, metrics, report

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from trial_bag_fixture import (  # noqa: E402
    CX, CY, DT, FX, FY, LATERAL_MISS, REST_DRIFT, REST_FRAMES, SETTLE_FRAMES, TARGET,
    TARGET_BRANCH, TRACKER_OFFSET, camera_position, world_R_camera, write_trial_bag)


@pytest.fixture
def trial_bag(tmp_path):
    path = str(tmp_path / "trial_003.bag")
    write_trial_bag(path)
    return path


def test_recomputes_known_metrics(trial_bag):
    trial, series = bag_reader.analyse_bag(trial_bag)
    assert trial.outcome == "REACHED" and trial.trial == 3 and trial.seed == 11
    assert trial.target_id == 7 and trial.control_law == "ibvs"
    # At the stop frame 3 mm off; the arm then drifts 1 mm further before it rests.
    assert trial.e_pos_stop_mm == pytest.approx(1000 * LATERAL_MISS, abs=1e-6)
    assert trial.e_pos_mm == pytest.approx(1000 * (LATERAL_MISS + REST_DRIFT), abs=1e-6)
    assert trial.rest_drift_mm == pytest.approx(1000 * REST_DRIFT, abs=1e-6)
    # Moving until frame 32, at rest from 33: the third frame at rest is 35, five after the stop.
    assert trial.time_to_rest_s == pytest.approx((SETTLE_FRAMES + REST_FRAMES - 1) * DT, abs=1e-6)
    assert trial.collisions == "" and trial.shear_contacts == 0
    # The target ends 3 mm to the left of the optical axis at 0.20 m: 615 * 0.003 / 0.2 px.
    assert trial.final_pixel_error_true == pytest.approx(FX * LATERAL_MISS / 0.20, abs=1e-6)
    assert trial.mean_tracker_error == pytest.approx(math.hypot(*TRACKER_OFFSET), abs=1e-6)
    expected_tracked = math.hypot(-FX * LATERAL_MISS / 0.20 + TRACKER_OFFSET[0], TRACKER_OFFSET[1])
    assert trial.final_pixel_error_tracked == pytest.approx(expected_tracked, abs=1e-6)
    assert trial.duration_s == pytest.approx(30 * DT, abs=1e-6)
    assert trial.cycles == 31
    assert trial.initial_offset_px > 50.0
    assert len(series.previews) == 9 and len(series.time) == 45
    assert series.tf_gaps == 0


def test_with_wind_the_error_is_against_the_target_where_it_is_then(tmp_path):
    """The simulator records each frame's moving target position with wind: the camera here
    follows a target that sways 8 mm along world z, and the figures are against the target
    at the stop frame and at rest, not at its rest position."""
    path = str(tmp_path / "trial_003.bag")
    write_trial_bag(path, wind_offset=lambda k: np.array([0.0, 0.0, 0.008 * math.sin(0.2 * k)]))
    trial, _ = bag_reader.analyse_bag(path)
    assert trial.e_pos_stop_mm == pytest.approx(1000 * LATERAL_MISS, abs=1e-6)
    assert trial.e_pos_mm == pytest.approx(1000 * (LATERAL_MISS + REST_DRIFT), abs=1e-6)
    assert trial.final_pixel_error_true == pytest.approx(FX * LATERAL_MISS / 0.20, abs=1e-6)
    assert trial.mean_tracker_error == pytest.approx(math.hypot(*TRACKER_OFFSET), abs=1e-6)


def test_the_blade_plane_error_is_measured_at_rest_against_the_cut_plane(tmp_path):
    # The real shear's blade: normal (0, 0.924, 0.383) in pruner_tcp (= the optical frame
    # here); the camera looks along world +y, so in the world it is (0, 0.383, -0.924).
    normal_in_tcp = np.array([0.0, 0.92388, 0.38268])
    blade_in_tcp = Rotation.align_vectors([normal_in_tcp], [[0.0, 0.0, 1.0]])[0].as_matrix()
    normal = world_R_camera @ normal_in_tcp
    # A branch 30 degrees off that normal, across it toward world x.
    axis = math.cos(math.radians(30)) * normal + math.sin(math.radians(30)) * np.array([1, 0, 0])
    path = str(tmp_path / "trial_003.bag")
    write_trial_bag(path, blade_in_tcp=blade_in_tcp, branch_axis=axis)
    trial, _ = bag_reader.analyse_bag(path)
    assert trial.cut_plane_error_deg == pytest.approx(30.0, abs=1e-4)
    # A cut tilted by 30 degrees: the plane the trial asked for is another one.
    write_trial_bag(path, blade_in_tcp=blade_in_tcp, branch_axis=axis, cut_angle=math.radians(30))
    tilted, _ = bag_reader.analyse_bag(path)
    expected = metrics.plane_angle_deg(
        normal, metrics.cut_plane_normal(axis, (0, 0, 1), math.radians(30)))
    assert tilted.cut_plane_error_deg == pytest.approx(expected, abs=1e-4)
    assert abs(expected - 30.0) > 5.0
    # A bag without the blade frame (an older robot description): not measured.
    write_trial_bag(path, branch_axis=axis)
    assert math.isnan(bag_reader.analyse_bag(path)[0].cut_plane_error_deg)


def test_the_cut_is_at_rest_unless_the_servo_states_it(tmp_path):
    """Without a cut stamp the cut waits for the arm to rest; a servo with motion compensation
    states it, and the error is then between the two frames around it (the arm drifts 1 mm
    over the 3 frames after the stop: half way through frame 31, 0.5 mm)."""
    at_rest = str(tmp_path / "trial_003.bag")
    write_trial_bag(at_rest)
    trial, _ = bag_reader.analyse_bag(at_rest)
    assert trial.cut_at == "rest" and trial.e_pos_cut_mm == trial.e_pos_mm
    following = str(tmp_path / "trial_004.bag")
    write_trial_bag(following, cut_at=31.5)
    trial, _ = bag_reader.analyse_bag(following)
    assert trial.cut_at == "following"
    assert trial.e_pos_cut_mm == pytest.approx(1000 * (LATERAL_MISS + REST_DRIFT / 2), abs=1e-6)
    assert trial.e_pos_mm == pytest.approx(1000 * (LATERAL_MISS + REST_DRIFT), abs=1e-6)
    summary = metrics.summarize([trial])
    assert summary["cuts_while_following"] == 1
    assert summary["mean_ee_error_cut_mm"] == pytest.approx(trial.e_pos_cut_mm)
    assert summary["cut_success_5mm"] == 100.0 and summary["cut_success_2mm"] == 0.0


def test_report_writes_every_artefact_and_skips_bad_bags(tmp_path):
    run = tmp_path / "run"
    (run / "bags").mkdir(parents=True)
    write_trial_bag(str(run / "bags" / "trial_000.bag"), trial_index=0)
    write_trial_bag(str(run / "bags" / "trial_001.bag"), trial_index=1)
    truncated = run / "bags" / "trial_002.bag"
    write_trial_bag(str(truncated))
    with open(truncated, "r+b") as stream:
        stream.truncate(os.path.getsize(truncated) // 2)
    (run / "bags" / "trial_003.bag").write_bytes(b"this is not a bag")
    summary = report.write_report(str(run), progress=False, title="test")
    assert summary["bags_found"] == 4 and summary["total_trials"] == 2
    assert len(summary["bags_skipped"]) == 2
    assert any("trial_003.bag" in problem for problem in summary["bags_skipped"])
    assert summary["mean_ee_error_mm"] == pytest.approx(4.0, abs=1e-6)
    assert summary["mean_ee_error_stop_mm"] == pytest.approx(3.0, abs=1e-6)
    assert summary["success_5mm"] == 100.0 and summary["success_2mm"] == 0.0
    out = run / "report"
    for name in ("report.md", "trials.csv", "summary.json", "initial_positions.png",
                 "ee_error_histogram.png", "error_depth_vs_time.png", "camera_view.gif"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "summary.json").read_text())["total_trials"] == 2
    markdown = (out / "report.md").read_text()
    assert "| Mean EE error (at rest) | 4.00 mm | 4.28 mm |" in markdown
    assert "| Mean EE error (stop frame) | 3.00 mm | n/a |" in markdown
    assert "Skipped bags" in markdown
    assert len((out / "trials.csv").read_text().splitlines()) == 3


def test_a_folder_of_shards_gives_one_report_in_trial_order(tmp_path):
    run = tmp_path / "run"
    for shard, trials in (("shard_0_of_2", (0, 2)), ("shard_1_of_2", (1,))):
        (run / shard / "bags").mkdir(parents=True)
        for trial in trials:
            write_trial_bag(str(run / shard / "bags" / ("trial_%03d.bag" % trial)),
                            trial_index=trial, reached_at=30 + trial)
    summary = report.write_report(str(run), progress=False)
    assert summary["total_trials"] == 3 and summary["bags_skipped"] == []
    rows = (run / "report" / "trials.csv").read_text().splitlines()[1:]
    assert [row.split(",")[0] for row in rows] == ["0", "1", "2"]


def test_a_bag_without_servo_states_is_a_clear_problem(tmp_path):
    path = str(tmp_path / "empty.bag")
    with rosbag.Bag(path, "w") as bag:
        bag.write(bag_reader.CAMERA_INFO, CameraInfo(), rospy.Time(1.0))
    with pytest.raises(bag_reader.BagProblem, match="/servo/state"):
        bag_reader.analyse_bag(path)


def test_report_of_trials_that_all_failed(tmp_path):
    run = tmp_path / "run"
    (run / "bags").mkdir(parents=True)
    write_trial_bag(str(run / "bags" / "trial_000.bag"), reached_at=1000)  # never reaches
    summary = report.write_report(str(run), progress=False)
    assert summary["total_trials"] == 1 and summary["reached"] == 0
    assert summary["success_10mm"] == 0.0
    assert (run / "report" / "initial_positions.png").stat().st_size > 0


def test_camera_sequence_gives_each_preview_its_true_pixel(trial_bag):
    sequence = bag_reader.camera_sequence(trial_bag)
    assert sequence.target_id == 7 and sequence.frame_step == 5
    assert len(sequence.frames) == 9
    assert sequence.intrinsics == (FX, FY, CX, CY) and sequence.image_size == (640, 480)
    assert sequence.query_stamp == pytest.approx(100.0)
    assert sequence.end_stamp == pytest.approx(100.0 + 30 * DT)  # the first REACHED state
    for index, (stamp, jpeg, truth) in enumerate(sequence.frames):
        k = 5 * index
        assert stamp == pytest.approx(100.0 + k * DT)
        in_camera = world_R_camera.T @ (TARGET - camera_position(k, 30))
        assert truth == pytest.approx((FX * in_camera[0] / in_camera[2] + CX,
                                       FY * in_camera[1] / in_camera[2] + CY), abs=1e-6)
        assert jpeg[:2] == b"\xff\xd8"  # the JPEG as recorded


def test_a_contact_of_the_arm_with_any_other_object_is_a_collision(tmp_path):
    path = str(tmp_path / "collision.bag")
    write_trial_bag(path, contacts={12: [("shear_link", TARGET_BRANCH, 0.002)],
                                    13: [("shear_link", TARGET_BRANCH, 0.004)],
                                    20: [("wrist_1_link", "tree_2/branch_9", 0.0105)],
                                    21: [("camera_link", TARGET_BRANCH, 0.001)]})
    trial, _ = bag_reader.analyse_bag(path)
    assert trial.outcome == "COLLISION" and not trial.reached
    assert trial.collisions == "camera_link>%s wrist_1_link>tree_2/branch_9" % TARGET_BRANCH
    assert "wrist_1_link>tree_2/branch_9" in trial.reason and "10.5 mm" in trial.reason
    assert trial.shear_contacts == 2 and trial.shear_penetration_mm == pytest.approx(4.0)


def test_the_shear_on_the_target_branch_is_allowed_and_counted(tmp_path):
    path = str(tmp_path / "cut.bag")
    write_trial_bag(path, contacts={k: [("shear_link", TARGET_BRANCH, 0.001 * k)]
                                    for k in (28, 29, 30)})
    trial, _ = bag_reader.analyse_bag(path)
    assert trial.outcome == "REACHED" and trial.collisions == ""
    assert trial.shear_contacts == 3 and trial.shear_penetration_mm == pytest.approx(30.0)


def test_a_contact_after_the_arm_rests_is_not_the_run(tmp_path):
    path = str(tmp_path / "after.bag")
    write_trial_bag(path, contacts={40: [("forearm_link", "post_1", 0.01)]})  # rest frame: 35
    assert bag_reader.analyse_bag(path)[0].outcome == "REACHED"


@pytest.mark.parametrize("topic, frame", [
    (bag_reader.SERVO_STATE, 15), (bag_reader.SIM_STATUS, 33), (bag_reader.GROUND_TRUTH, 34),
    (bag_reader.TRACKED_POINTS, 5), (bag_reader.JOINT_STATES, 20), (bag_reader.CONTACTS, 1)])
def test_a_bag_with_a_gap_in_the_run_is_refused(tmp_path, topic, frame):
    path = str(tmp_path / "gap.bag")
    write_trial_bag(path, drop={topic: {frame}})
    with pytest.raises(bag_reader.BagProblem, match="gaps in the run.*" + topic):
        bag_reader.analyse_bag(path)


@pytest.mark.parametrize("frame", [0, 20, 35])
def test_a_run_with_a_frame_the_lockstep_did_not_wait_for_is_refused(tmp_path, frame):
    # Frame 35 is the rest frame, the run's last: its miss shows in frame 36's status.
    path = str(tmp_path / "missed.bag")
    write_trial_bag(path, missed_after=[frame])
    with pytest.raises(bag_reader.LockstepMiss, match="1 frame.*without the servo's answer"):
        bag_reader.analyse_bag(path)


def test_a_lockstep_miss_before_or_after_the_run_is_not_the_run(tmp_path):
    # Missed before the first frame (the nodes coming up: the count starts at 1) and after rest.
    path = str(tmp_path / "outside.bag")
    write_trial_bag(path, missed_after=[36, 40])
    assert bag_reader.analyse_bag(path)[0].outcome == "REACHED"


def test_a_gap_outside_the_run_is_not_a_gap_and_tf_gaps_are_counted(tmp_path):
    path = str(tmp_path / "tail.bag")
    write_trial_bag(path, drop={bag_reader.SIM_STATUS: {40}, bag_reader.TF: {3, 4}})
    trial, series = bag_reader.analyse_bag(path)
    assert trial.outcome == "REACHED" and series.tf_gaps == 2


def test_frames_rendered_after_the_last_servo_state_are_not_the_run(tmp_path):
    """A trial that ends without a rest frame (LOST, FAULT, a timeout) ends at its last servo
    state; the simulator may render a frame or two more before the servo stops, as many as the
    machine's timing lets it, and their joint states and contacts, a camera latency later, may
    never be recorded. Such a bag is the whole run (trial 6 of a low-sun `paper` campaign was
    refused for it, and the report counted 39 trials of 40)."""
    path = str(tmp_path / "ended.bag")
    write_trial_bag(path, frames=40, reached_at=40, states_until=37)
    trial, _ = bag_reader.analyse_bag(path)
    assert trial.outcome == "TIMEOUT" and trial.cycles == 38
    write_trial_bag(path, frames=40, reached_at=40, states_until=37,
                    drop={bag_reader.CONTACTS: {37}})
    with pytest.raises(bag_reader.BagProblem, match="gaps in the run.*" + bag_reader.CONTACTS):
        bag_reader.analyse_bag(path)


def test_an_arm_that_never_rests_has_no_error_at_rest(tmp_path):
    path = str(tmp_path / "moving.bag")
    write_trial_bag(path, frames=34)  # ends one frame after the arm stopped moving
    trial, _ = bag_reader.analyse_bag(path)
    assert math.isnan(trial.e_pos_mm) and trial.e_pos_stop_mm == pytest.approx(3.0)


def test_an_occluded_target_is_counted_flagged_and_reacquired(tmp_path):
    """Hidden in frames 12-15 (ground truth), reported invisible in 13-16, tracked again
    after: 4 hidden, 3 of them flagged, 4 lost (0.13 s at 30 fps), re-acquired."""
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path, hidden={12, 13, 14, 15}, tracker_lost={13, 14, 15, 16})
    trial, _ = bag_reader.analyse_bag(path)
    assert (trial.occluded_frames, trial.flagged_frames, trial.lost_frames) == (4, 3, 4)
    assert trial.time_lost_s == pytest.approx(4 * DT)
    assert trial.reacquired == "yes"
    summary = metrics.summarize([trial])
    assert summary["occluded_trials"] == 1
    assert summary["flagged_hidden_frames_pct"] == pytest.approx(75.0)
    assert summary["reacquired_pct"] == 100.0


def test_a_target_never_tracked_again_after_the_occlusion_is_not_reacquired(tmp_path):
    path = str(tmp_path / "trial.bag")
    write_trial_bag(path, hidden={12, 13}, tracker_lost=set(range(12, 45)))
    trial, _ = bag_reader.analyse_bag(path)
    assert trial.occluded_frames == 2 and trial.reacquired == "no"
    assert trial.lost_frames == 19  # frames 12-30: the run ends at REACHED (frame 30)


def test_without_an_occluder_nothing_is_hidden(trial_bag):
    trial, _ = bag_reader.analyse_bag(trial_bag)
    assert (trial.occluded_frames, trial.lost_frames, trial.reacquired) == (0, 0, "")
    assert "occluded_trials" not in metrics.summarize([trial])
