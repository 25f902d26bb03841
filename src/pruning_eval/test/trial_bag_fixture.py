"""A synthetic trial bag with known figures, written the way the trial manager records one
(shared by the bag analysis tests)."""
import math

import numpy as np
import rosbag
import rospy
from cv_bridge import CvBridge
from geometry_msgs.msg import Point, Pose, TransformStamped
from pruning_description.urdf_builder import ARM_JOINTS
from pruning_msgs.msg import (Contact, Contacts, GroundTruth, PruningPoint, PruningPoints,
                              ServoState, SimStatus, TrackedPoint, TrackedPoints, TrialResult)
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import CameraInfo, CompressedImage, JointState
from tf2_msgs.msg import TFMessage

from pruning_eval import bag_reader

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
    (message.transform.translation.x, message.transform.translation.y,
     message.transform.translation.z) = translation
    q = Rotation.from_matrix(rotation).as_quat()
    (message.transform.rotation.x, message.transform.rotation.y,
     message.transform.rotation.z, message.transform.rotation.w) = q
    return message


REST_DRIFT = 0.001             # [m] pruner_tcp moves on 1 mm (along camera x) after the stop
SETTLE_FRAMES = 3              # frames the arm still moves after the stop frame
REST_FRAMES = 3                # the rest rule of the synthetic trial's start message
LATENCY = 2 * DT               # capture to publish: joint states, contacts and /tf go out then
TARGET_BRANCH = "tree_1/branch_4"


def pose(position, rotation):
    message = Pose()
    message.position.x, message.position.y, message.position.z = position
    q = Rotation.from_matrix(rotation).as_quat()
    message.orientation.x, message.orientation.y, message.orientation.z, message.orientation.w = q
    return message


def camera_position(k, reached_at, target=TARGET):
    """The synthetic camera's position at frame k: a straight approach that stops LATERAL_MISS
    off the target at frame reached_at, then drifts REST_DRIFT over SETTLE_FRAMES frames."""
    final_camera = target - 0.20 * world_R_camera[:, 2] + LATERAL_MISS * world_R_camera[:, 0]
    start_camera = final_camera + np.array([0.10, -0.35, -0.06])
    alpha = min(1.0, k / float(reached_at))
    settled = min(max(k - reached_at, 0), SETTLE_FRAMES) / float(SETTLE_FRAMES)
    return ((1 - alpha) * start_camera + alpha * final_camera
            + settled * REST_DRIFT * world_R_camera[:, 0])


def write_trial_bag(path, frames=45, aligning=10, reached_at=30, target_id=7, contacts=None,
                    drop=None, wind_offset=None, hidden=None, tracker_lost=None, cut_at=None,
                    missed_after=(), trial_index=3, blade_in_tcp=None, branch_axis=None,
                    cut_angle=0.0, states_until=None):
    """A trial bag as the trial manager records it. contacts: {frame: [(link, object,
    penetration [m])]}; drop: {topic: set of frames whose message is left out} (a gap);
    wind_offset: a function of the frame, the target's displacement from its rest position
    [m, world] (recorded in the ground truth as the simulator does with wind; the camera
    follows the displaced target); hidden: frames in which the target is hidden from the camera
    (an occluder crossing, recorded in the ground truth as the simulator does); tracker_lost:
    frames in which the tracker reports the target invisible; cut_at: the frame (a float: between
    two captures) at which a servo with motion compensation states its cut, from the stop on;
    missed_after: frames whose answer the simulator's lockstep did not wait for (each counts in
    the missed_commands of the frames after it); blade_in_tcp: the rotation of shear_blade in
    pruner_tcp (recorded in /tf_static, as robot_state_publisher does), None = a robot without
    it; branch_axis: the target branch's axis (world), cut_angle: the trial's [rad];
    states_until: the frame of the last servo state (the trial ended there), after which the
    simulator rendered the remaining frames (status, ground truth) and nothing else came in."""
    contacts = contacts or {}
    drop = drop or {}
    jpeg = CvBridge().cv2_to_compressed_imgmsg(np.full((120, 160, 3), 90, np.uint8),
                                               dst_format="jpeg").data

    def write(bag, topic, k, message, stamp):
        if k not in drop.get(topic, ()):
            bag.write(topic, message, stamp)

    with rosbag.Bag(path, "w") as bag:
        t0 = rospy.Time(100.0)
        start = TrialResult(trial_index=trial_index, seed=11, target_id=target_id,
                            control_law="ibvs", tracker_backend="klt", outcome="STARTED",
                            rest_speed=0.002,
                            rest_frames=REST_FRAMES, shear_links=["shear_link"],
                            cut_angle=cut_angle)

        def target_at(k):
            return TARGET + (wind_offset(k) if wind_offset else 0.0)

        camera = camera_position(0, reached_at, target_at(0))
        in_camera = world_R_camera.T @ (target_at(0) - camera)
        start.initial_u = FX * in_camera[0] / in_camera[2] + CX
        start.initial_v = FY * in_camera[1] / in_camera[2] + CY
        start.header.stamp = t0
        bag.write(bag_reader.TRIAL_START, start, t0)
        points = PruningPoints(points=[PruningPoint(id=target_id, branch_name=TARGET_BRANCH),
                                       PruningPoint(id=8)])
        (points.points[0].position.x, points.points[0].position.y,
         points.points[0].position.z) = TARGET
        points.points[1].position.x = 5.0
        if branch_axis is not None:
            (points.points[0].axis.x, points.points[0].axis.y,
             points.points[0].axis.z) = branch_axis
        bag.write(bag_reader.PRUNING_POINTS, points, t0)
        static = [transform("camera_color_optical_frame", "pruner_tcp", t0, (0, 0, 0.20),
                            np.eye(3))]
        if blade_in_tcp is not None:
            static.append(transform("pruner_tcp", "shear_blade", t0, (0, 0, 0), blade_in_tcp))
        bag.write(bag_reader.TF_STATIC, TFMessage(static), t0)
        for k in range(frames):
            stamp = rospy.Time(100.0 + k * DT)
            published = stamp + rospy.Duration(LATENCY)
            camera = camera_position(k, reached_at, target_at(k))
            moving = k < reached_at + SETTLE_FRAMES
            status = SimStatus(frame=k + 1, mode="lockstep", camera_latency=LATENCY,
                               missed_commands=1 + sum(1 for m in missed_after if m < k))
            status.header.stamp = stamp
            write(bag, bag_reader.SIM_STATUS, k, status, stamp)
            truth = GroundTruth(frame=k + 1, camera_pose=pose(camera, world_R_camera),
                                tcp_pose=pose(camera + 0.20 * world_R_camera[:, 2], world_R_camera),
                                max_joint_speed=0.3 if moving else 0.0)
            if hidden is not None:
                truth.occluded_point_id = target_id
                truth.occluded_point_visible = k not in hidden
            else:
                truth.occluded_point_id = -1
            if wind_offset:
                truth.pruning_point_ids = [8, target_id]
                truth.pruning_point_positions = [Point(x=5.0), Point(*target_at(k))]
            truth.header.stamp = stamp
            write(bag, bag_reader.GROUND_TRUTH, k, truth, stamp)
            if states_until is not None and k > states_until:
                continue
            joints = JointState(name=[ARM_JOINTS[0]], position=[0.01 * k])
            joints.header.stamp = published
            write(bag, bag_reader.JOINT_STATES, k, joints, published)
            write(bag, bag_reader.TF, k,
                  TFMessage([transform("world", "camera_color_optical_frame", published,
                                       camera, world_R_camera)]), published)
            touching = Contacts(contacts=[Contact(robot_link=link, world_object=name,
                                                  penetration=depth)
                                          for link, name, depth in contacts.get(k, [])])
            touching.header.stamp = published
            write(bag, bag_reader.CONTACTS, k, touching, published)
            info = CameraInfo(width=640, height=480, K=[FX, 0, CX, 0, FY, CY, 0, 0, 1])
            info.header.stamp = stamp
            bag.write(bag_reader.CAMERA_INFO, info, stamp)
            in_camera = world_R_camera.T @ (target_at(k) - camera)
            u, v = FX * in_camera[0] / in_camera[2] + CX, FY * in_camera[1] / in_camera[2] + CY
            tracked = TrackedPoints(points=[TrackedPoint(id=target_id, u=u + TRACKER_OFFSET[0],
                                                         v=v + TRACKER_OFFSET[1],
                                                         visible=k not in (tracker_lost or ()),
                                                         confidence=0.9, fresh=True)])
            tracked.header.stamp = stamp
            write(bag, bag_reader.TRACKED_POINTS, k, tracked, stamp)
            phase = (ServoState.ALIGNING if k < aligning else
                     ServoState.APPROACHING if k < reached_at else ServoState.REACHED)
            state = ServoState(phase=phase, target_id=target_id,
                               pixel_error=math.hypot(CX - u, CY - v),
                               depth=float(in_camera[2]), cycles=k + 1)
            if cut_at is not None and k >= reached_at:
                state.cut_stamp = rospy.Time(100.0 + cut_at * DT)
            state.header.stamp = stamp
            write(bag, bag_reader.SERVO_STATE, k, state, stamp)
            if k % 5 == 0:
                preview = CompressedImage(format="jpeg", data=jpeg)
                preview.header.stamp = stamp
                bag.write(bag_reader.CAMERA_PREVIEW, preview, stamp)
        verdict = TrialResult(trial_index=3,
                              outcome="REACHED" if reached_at < frames else "TIMEOUT")
        bag.write(bag_reader.TRIAL_RESULT, verdict, rospy.Time(100.0 + frames * DT))
