"""The headless analysis recomputes known figures from a bag the test writes itself."""
import json
import math
import os

import numpy as np
import pytest
import rosbag
import rospy
from geometry_msgs.msg import TransformStamped
from pruning_msgs.msg import PruningPoint, PruningPoints, ServoState, TrackedPoint, TrackedPoints, TrialResult
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import CameraInfo, CompressedImage
from tf2_msgs.msg import TFMessage

from pruning_eval import bag_reader, report

FX = FY = 615.0
CX, CY = 320.0, 240.0
DT = 1.0 / 30.0
TARGET = np.array([0.05, 0.8, 1.25])
# Camera looking along world +y: optical x = world x, y = world -z, z = world y.
world_R_camera = np.column_stack([[1, 0, 0], [0, 0, -1], [0, 1, 0]]).astype(float)
LATERAL_MISS = 0.003           # [m] the camera stops 3 mm off to the right of the target
TRACKER_OFFSET = (1.0, -0.5)   # [px] the "tracker" reports this far from the truth


def transform(parent, child, stamp, translation, rotation):
    message = TransformStamped()
    message.header.frame_id, message.child_frame_id, message.header.stamp = parent, child, stamp
    message.transform.translation.x, message.transform.translation.y, message.transform.translation.z = translation
    q = Rotation.from_matrix(rotation).as_quat()
    (message.transform.rotation.x, message.transform.rotation.y,
     message.transform.rotation.z, message.transform.rotation.w) = q
    return message


def write_trial_bag(path, frames=40, aligning=10, reached_at=30, target_id=7):
    final_camera = TARGET - 0.20 * world_R_camera[:, 2] + LATERAL_MISS * world_R_camera[:, 0]
    start_camera = final_camera + np.array([0.10, -0.35, -0.06])
    jpeg = bytes(np.frombuffer(__import__("cv2").imencode(".jpg", np.full((120, 160, 3), 90, np.uint8))[1], np.uint8))
    with rosbag.Bag(path, "w") as bag:
        t0 = rospy.Time(100.0)
        start = TrialResult(trial_index=3, seed=11, target_id=target_id, control_law="ibvs",
                            tracker_backend="klt", outcome="STARTED")
        start.header.stamp = t0
        bag.write(bag_reader.TRIAL_START, start, t0)
        points = PruningPoints(points=[PruningPoint(id=target_id), PruningPoint(id=8)])
        points.points[0].position.x, points.points[0].position.y, points.points[0].position.z = TARGET
        points.points[1].position.x = 5.0
        bag.write(bag_reader.PRUNING_POINTS, points, t0)
        static = transform("camera_color_optical_frame", "pruner_tcp", t0, (0, 0, 0.20), np.eye(3))
        bag.write(bag_reader.TF_STATIC, TFMessage([static]), t0)
        for k in range(frames):
            stamp = rospy.Time(100.0 + k * DT)
            alpha = min(1.0, k / float(reached_at))
            camera = (1 - alpha) * start_camera + alpha * final_camera
            bag.write(bag_reader.TF, TFMessage([transform("world", "camera_color_optical_frame", stamp,
                                                          camera, world_R_camera)]), stamp)
            info = CameraInfo(width=640, height=480, K=[FX, 0, CX, 0, FY, CY, 0, 0, 1])
            info.header.stamp = stamp
            bag.write(bag_reader.CAMERA_INFO, info, stamp)
            in_camera = world_R_camera.T @ (TARGET - camera)
            u, v = FX * in_camera[0] / in_camera[2] + CX, FY * in_camera[1] / in_camera[2] + CY
            tracked = TrackedPoints(points=[TrackedPoint(id=target_id, u=u + TRACKER_OFFSET[0],
                                                         v=v + TRACKER_OFFSET[1], visible=True,
                                                         confidence=0.9, fresh=True)])
            tracked.header.stamp = stamp
            bag.write(bag_reader.TRACKED_POINTS, tracked, stamp)
            phase = (ServoState.ALIGNING if k < aligning else
                     ServoState.APPROACHING if k < reached_at else ServoState.REACHED)
            state = ServoState(phase=phase, target_id=target_id, pixel_error=math.hypot(CX - u, CY - v),
                               depth=float(in_camera[2]))
            state.header.stamp = stamp
            bag.write(bag_reader.SERVO_STATE, state, stamp)
            if k % 5 == 0:
                preview = CompressedImage(format="jpeg", data=jpeg)
                preview.header.stamp = stamp
                bag.write(bag_reader.CAMERA_PREVIEW, preview, stamp)
        verdict = TrialResult(trial_index=3, outcome="REACHED" if reached_at < frames else "TIMEOUT")
        bag.write(bag_reader.TRIAL_RESULT, verdict, rospy.Time(100.0 + frames * DT))


@pytest.fixture
def trial_bag(tmp_path):
    path = str(tmp_path / "trial_003.bag")
    write_trial_bag(path)
    return path


def test_recomputes_known_metrics(trial_bag):
    trial, series = bag_reader.analyse_bag(trial_bag)
    assert trial.outcome == "REACHED" and trial.trial == 3 and trial.seed == 11
    assert trial.target_id == 7 and trial.control_law == "ibvs"
    assert trial.e_pos_mm == pytest.approx(1000 * LATERAL_MISS, abs=1e-6)
    # The target ends 3 mm to the left of the optical axis at 0.20 m: 615 * 0.003 / 0.2 px.
    assert trial.final_pixel_error_true == pytest.approx(FX * LATERAL_MISS / 0.20, abs=1e-6)
    assert trial.mean_tracker_error == pytest.approx(math.hypot(*TRACKER_OFFSET), abs=1e-6)
    expected_tracked = math.hypot(-FX * LATERAL_MISS / 0.20 + TRACKER_OFFSET[0], TRACKER_OFFSET[1])
    assert trial.final_pixel_error_tracked == pytest.approx(expected_tracked, abs=1e-6)
    assert trial.duration_s == pytest.approx(30 * DT, abs=1e-6)
    assert trial.cycles == 31
    assert trial.initial_offset_px > 50.0
    assert len(series.previews) == 8 and len(series.time) == 40


def test_report_writes_every_artefact_and_skips_bad_bags(tmp_path):
    run = tmp_path / "run"
    (run / "bags").mkdir(parents=True)
    write_trial_bag(str(run / "bags" / "trial_000.bag"))
    write_trial_bag(str(run / "bags" / "trial_001.bag"))
    truncated = run / "bags" / "trial_002.bag"
    write_trial_bag(str(truncated))
    with open(truncated, "r+b") as stream:
        stream.truncate(os.path.getsize(truncated) // 2)
    (run / "bags" / "trial_003.bag").write_bytes(b"this is not a bag")
    summary = report.write_report(str(run), progress=False, title="test")
    assert summary["bags_found"] == 4 and summary["total_trials"] == 2
    assert len(summary["bags_skipped"]) == 2
    assert any("trial_003.bag" in problem for problem in summary["bags_skipped"])
    assert summary["mean_ee_error_mm"] == pytest.approx(3.0, abs=1e-6)
    assert summary["success_5mm"] == 100.0
    out = run / "report"
    for name in ("report.md", "trials.csv", "summary.json", "initial_positions.png",
                 "ee_error_histogram.png", "error_depth_vs_time.png", "camera_view.gif"):
        assert (out / name).stat().st_size > 0, name
    assert json.loads((out / "summary.json").read_text())["total_trials"] == 2
    markdown = (out / "report.md").read_text()
    assert "| Mean EE error | 3.00 mm | 4.28 mm |" in markdown
    assert "Skipped bags" in markdown
    assert len((out / "trials.csv").read_text().splitlines()) == 3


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
    assert sequence.intrinsics == (FX, FY, CX, CY) and sequence.image_size == (640, 480)
    assert sequence.query_stamp == pytest.approx(100.0)
    assert sequence.end_stamp == pytest.approx(100.0 + 30 * DT)  # the first REACHED state
    assert len(sequence.frames) == 8
    final_camera = TARGET - 0.20 * world_R_camera[:, 2] + LATERAL_MISS * world_R_camera[:, 0]
    start_camera = final_camera + np.array([0.10, -0.35, -0.06])
    for index, (stamp, jpeg, truth) in enumerate(sequence.frames):
        k = 5 * index
        assert stamp == pytest.approx(100.0 + k * DT)
        alpha = min(1.0, k / 30.0)
        in_camera = world_R_camera.T @ (TARGET - ((1 - alpha) * start_camera + alpha * final_camera))
        assert truth == pytest.approx((FX * in_camera[0] / in_camera[2] + CX,
                                       FY * in_camera[1] / in_camera[2] + CY), abs=1e-6)
        assert jpeg[:2] == b"\xff\xd8"  # the JPEG as recorded
