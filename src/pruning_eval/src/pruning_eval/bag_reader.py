"""Reads one trial's rosbag and recomputes its figures from the raw topics (no roscore).

Ground truth comes only from what the bag holds: the target's 3D point (/sim/pruning_points),
the pruner_tcp and camera poses (/tf, /tf_static, looked up offline in a tf2 buffer), the
camera intrinsics (/camera/color/camera_info), the tracked points and the servo states.
The trial manager's own verdict (/eval/trial_result) is used only for the outcome and reason.
"""
import dataclasses
import math
import warnings

import numpy as np
import rosbag
import rospy
import tf2_py as tf2

from pruning_eval import metrics

# The topics a trial bag holds (the trial manager records exactly these).
TRIAL_START = "/eval/trial_start"        # pruning_msgs/TrialResult, the trial's set-up
TRIAL_RESULT = "/eval/trial_result"      # pruning_msgs/TrialResult, the manager's verdict
CAMERA_PREVIEW = "/eval/camera_preview"  # sensor_msgs/CompressedImage, subsampled colour
CAMERA_INFO = "/camera/color/camera_info"
TRACKED_POINTS = "/tracker/points"
SERVO_STATE = "/servo/state"
PRUNING_POINTS = "/sim/pruning_points"
JOINT_STATES = "/joint_states"
JOINT_COMMAND = "/scaled_pos_joint_traj_controller/command"
CONTACTS = "/sim/contacts"
SIM_STATUS = "/sim/status"
TF = "/tf"
TF_STATIC = "/tf_static"
RECORDED_TOPICS = (TRIAL_START, TRIAL_RESULT, CAMERA_PREVIEW, CAMERA_INFO, TRACKED_POINTS,
                   SERVO_STATE, PRUNING_POINTS, JOINT_STATES, JOINT_COMMAND, CONTACTS,
                   SIM_STATUS, TF, TF_STATIC)

WORLD_FRAME = "world"
CAMERA_FRAME = "camera_color_optical_frame"
TCP_FRAME = "pruner_tcp"
PHASE_NAMES = {0: "IDLE", 1: "ALIGNING", 2: "APPROACHING", 3: "REACHED", 4: "LOST", 5: "FAULT"}
ACTIVE_PHASES = (1, 2)
END_PHASES = (3, 5)  # REACHED, FAULT


class BagProblem(Exception):
    """A bag that cannot be analysed (truncated, corrupt, or missing what a trial needs)."""


@dataclasses.dataclass
class TrialSeries:
    """What the report plots for one trial: time [s from start] against the servo's view."""
    time: np.ndarray
    pixel_error: np.ndarray
    depth: np.ndarray
    previews: list            # [(stamp_sec, jpeg bytes)]
    tracked: dict             # stamp_sec -> (u, v, visible)


def _stamp(header_or_time):
    stamp = getattr(header_or_time, "stamp", header_or_time)
    return stamp.to_sec()


def _read_messages(path):
    try:
        bag = rosbag.Bag(path)
    except (rosbag.ROSBagException, OSError, ValueError) as error:
        raise BagProblem("cannot open %s: %s" % (path, error)) from error
    topics = {topic: [] for topic in RECORDED_TOPICS}
    try:
        for topic, message, _ in bag.read_messages(topics=list(RECORDED_TOPICS)):
            topics[topic].append(message)
    except (rosbag.ROSBagException, OSError, ValueError, EOFError) as error:
        raise BagProblem("cannot read %s: %s" % (path, error)) from error
    finally:
        bag.close()
    return topics


def _tf_buffer(topics):
    # BufferCore, not tf2_ros.Buffer: the latter registers with a ROS master.
    buffer = tf2.BufferCore(rospy.Duration(1e6))
    with warnings.catch_warnings():
        # Messages read from a bag have the bag's own generated classes, which tf2 warns
        # about although their fields are exactly geometry_msgs' fields.
        warnings.filterwarnings("ignore", message=".* should be of type ")
        for message in topics[TF_STATIC]:
            for transform in message.transforms:
                buffer.set_transform_static(transform, "bag")
        for message in topics[TF]:
            for transform in message.transforms:
                buffer.set_transform(transform, "bag")
    return buffer


def _position_in(buffer, frame, point_world, stamp):
    """point_world expressed in frame at stamp, or None when tf cannot tell."""
    try:
        transform = buffer.lookup_transform_core(frame, WORLD_FRAME, rospy.Time.from_sec(stamp))
    except tf2.TransformException:
        return None
    t, q = transform.transform.translation, transform.transform.rotation
    x, y, z, w = q.x, q.y, q.z, q.w
    rotation = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
    return rotation @ np.asarray(point_world) + np.array([t.x, t.y, t.z])


def _target(topics, target_id):
    for message in reversed(topics[PRUNING_POINTS]):
        for point in message.points:
            if point.id == target_id:
                return np.array([point.position.x, point.position.y, point.position.z])
    if topics[TRIAL_START]:
        p = topics[TRIAL_START][0].target_position
        return np.array([p.x, p.y, p.z])
    raise BagProblem("no ground-truth position for target %d" % target_id)


def _target_point(message, target_id):
    for point in message.points:
        if point.id == target_id:
            return point
    return None


@dataclasses.dataclass
class _Run:
    """What every reading of a trial bag starts from."""
    start: object             # the /eval/trial_start message, or None
    states: list              # servo states by stamp
    target_id: int
    target_world: np.ndarray  # the target's ground truth [m, world]
    intrinsics: tuple         # (fx, fy, cx, cy)
    buffer: object            # tf2 BufferCore of the bag's /tf and /tf_static
    t_start: float            # first ALIGNING / APPROACHING state
    terminal: object          # the state that ended the run (or the last one)


def _run_of(path, topics, with_tf=True):
    """The run a trial bag holds; with_tf=False skips building the tf buffer (figures that do
    not look up poses)."""
    if not topics[SERVO_STATE]:
        raise BagProblem("%s holds no %s message: not a trial bag, or cut short" % (path, SERVO_STATE))
    if not topics[CAMERA_INFO]:
        raise BagProblem("%s holds no %s message" % (path, CAMERA_INFO))
    start = topics[TRIAL_START][0] if topics[TRIAL_START] else None
    states = sorted(topics[SERVO_STATE], key=lambda s: _stamp(s.header))
    target_id = start.target_id if start else states[-1].target_id
    k = topics[CAMERA_INFO][0].K
    active = [s for s in states if s.phase in ACTIVE_PHASES]
    t_start = _stamp(active[0].header) if active else _stamp(states[0].header)
    # The run ends at REACHED or FAULT; LOST is an episode the servo may recover from (the
    # trial manager ends a trial LOST for longer than its grace: then the last LOST state).
    after = [s for s in states if _stamp(s.header) >= t_start]
    terminal = next((s for s in after if s.phase in END_PHASES),
                    next((s for s in reversed(after) if s.phase != 0), states[-1]))
    return _Run(start=start, states=states, target_id=target_id,
                target_world=_target(topics, target_id), intrinsics=(k[0], k[4], k[2], k[5]),
                buffer=_tf_buffer(topics) if with_tf else None, t_start=t_start, terminal=terminal)


def analyse_bag(path, trial_index=0):
    """(TrialMetrics, TrialSeries) of one trial bag; raises BagProblem."""
    topics = _read_messages(path)
    run = _run_of(path, topics)
    start, states, target_id, target_world = run.start, run.states, run.target_id, run.target_world
    verdict = topics[TRIAL_RESULT][-1] if topics[TRIAL_RESULT] else None
    fx, fy, cx, cy = run.intrinsics
    buffer = run.buffer
    t_start, terminal = run.t_start, run.terminal
    t_end = _stamp(terminal.header)

    trial = metrics.TrialMetrics(trial=start.trial_index if start else trial_index, bag=path)
    if start:
        trial.seed, trial.control_law, trial.tracker_backend = start.seed, start.control_law, start.tracker_backend
    trial.target_id = target_id
    trial.outcome = verdict.outcome if verdict else PHASE_NAMES.get(terminal.phase, "UNKNOWN")
    trial.reason = verdict.reason if verdict else terminal.reason
    trial.cycles = sum(1 for s in states if t_start <= _stamp(s.header) <= t_end)
    trial.duration_s = t_end - t_start
    trial.final_depth = terminal.depth

    tcp = _position_in(buffer, TCP_FRAME, target_world, t_end)
    if tcp is not None:
        trial.e_pos_mm = 1000.0 * float(np.linalg.norm(tcp))  # the target in the TCP frame

    tracked = {}
    tracker_errors = []
    # The camera's pose at an image's (capture) stamp comes from the joint states published
    # camera_latency later: the tracker is scored only on frames whose joint states the bag
    # holds from the run on (whether the last ones before the trial's pause made it into the
    # bag is a matter of timing, and the figures must not be).
    latency = max((s.camera_latency for s in topics[SIM_STATUS]), default=0.0)
    scored_from = t_start + latency + 2.0 / 30.0
    initial_true = (start.initial_u, start.initial_v) if start is not None else None
    for message in sorted(topics[TRACKED_POINTS], key=lambda m: _stamp(m.header)):
        stamp = _stamp(message.header)
        point = _target_point(message, target_id)
        truth = None
        if stamp >= scored_from or initial_true is None:
            camera_point = _position_in(buffer, CAMERA_FRAME, target_world, stamp)
            truth = metrics.project(camera_point, fx, fy, cx, cy) if camera_point is not None else None
        if initial_true is None and truth is not None:
            initial_true = truth
        if point is None:
            continue
        tracked[stamp] = (point.u, point.v, point.visible)
        if truth is not None and point.visible and scored_from <= stamp <= t_end:
            tracker_errors.append(math.hypot(point.u - truth[0], point.v - truth[1]))
        if stamp <= t_end:
            trial.final_pixel_error_tracked = metrics.pixel_error(point.u, point.v, cx, cy)
    if tracker_errors:
        trial.mean_tracker_error = float(np.mean(tracker_errors))
    if initial_true is not None:  # the simulator's projection when the target was chosen
        trial.initial_u, trial.initial_v = initial_true
        trial.initial_offset_px = metrics.pixel_error(initial_true[0], initial_true[1], cx, cy)
    camera_point = _position_in(buffer, CAMERA_FRAME, target_world, t_end)
    truth = metrics.project(camera_point, fx, fy, cx, cy) if camera_point is not None else None
    if truth is not None:
        trial.final_pixel_error_true = metrics.pixel_error(truth[0], truth[1], cx, cy)

    series = TrialSeries(
        time=np.array([_stamp(s.header) - t_start for s in states]),
        pixel_error=np.array([s.pixel_error for s in states]),
        depth=np.array([s.depth for s in states]),
        previews=[(_stamp(m.header), bytes(m.data)) for m in topics[CAMERA_PREVIEW]],
        tracked=tracked)
    return trial, series


@dataclasses.dataclass
class CameraSequence:
    """A trial's recorded camera view with the target's true pixel in every frame."""
    target_id: int
    intrinsics: tuple         # (fx, fy, cx, cy)
    image_size: tuple         # (width, height) of camera_info: the size the truth pixels are in
    frames: list              # [(stamp_sec, jpeg bytes, (u, v) true pixel or None)]
    query_stamp: float        # stamp of the first tracked point of the target (the query's frame)
    end_stamp: float          # the servo's end of the run (REACHED, LOST, ...)
    frame_step: int           # the trial manager kept every Nth camera frame (estimated)


def camera_sequence(path):
    """The colour previews of a trial bag with per-frame ground truth, to replay a tracker
    offline; raises BagProblem. For a faithful replay record with preview_every 1 and
    preview_scale 1 (trial_manager.yaml), so that every full-size frame is in the bag."""
    topics = _read_messages(path)
    if not topics[CAMERA_PREVIEW]:
        raise BagProblem("%s holds no camera previews" % path)
    run = _run_of(path, topics)
    target_id, intrinsics = run.target_id, run.intrinsics
    tracked_stamps = sorted(_stamp(m.header) for m in topics[TRACKED_POINTS]
                            if _target_point(m, target_id) is not None)
    if not tracked_stamps:
        raise BagProblem("%s holds no tracked point of target %d" % (path, target_id))
    frames = []
    for message in sorted(topics[CAMERA_PREVIEW], key=lambda m: _stamp(m.header)):
        stamp = _stamp(message.header)
        camera_point = _position_in(run.buffer, CAMERA_FRAME, run.target_world, stamp)
        truth = metrics.project(camera_point, *intrinsics) if camera_point is not None else None
        frames.append((stamp, bytes(message.data), truth))
    step = 1
    if len(frames) > 1 and len(tracked_stamps) > 1:
        preview_gap = np.median(np.diff([f[0] for f in frames]))
        tracked_gap = np.median(np.diff(tracked_stamps))
        step = max(1, int(round(preview_gap / tracked_gap))) if tracked_gap > 0 else 1
    info = topics[CAMERA_INFO][0]
    return CameraSequence(target_id=target_id, intrinsics=intrinsics,
                          image_size=(info.width, info.height), frames=frames,
                          query_stamp=tracked_stamps[0], end_stamp=_stamp(run.terminal.header),
                          frame_step=step)


@dataclasses.dataclass
class ControllerFigures:
    """How the simulated UR controller executed one trial's commands (docs/controller.md)."""
    bag: str
    camera_latency: float        # [s]
    speed_scaling_min: float     # lowest speed scaling factor in force during the run
    points_dropped: int          # trajectory points already passed on arrival
    trajectories_dropped: int    # trajectories whose every point had passed
    trajectories_rejected: int   # malformed
    moving_share: float          # share of the run's 2 ms ticks in which the setpoint moved
    max_setpoint_acceleration: float  # [rad/s^2]
    max_joint_step: float        # largest joint change between two frames [rad]
    frames: int                  # frames of the run


def controller_figures(path):
    """ControllerFigures of one trial bag, from its /sim/status, servo states and joint
    states; raises BagProblem."""
    topics = _read_messages(path)
    if not topics[SIM_STATUS]:
        raise BagProblem("%s holds no %s message" % (path, SIM_STATUS))
    run = _run_of(path, topics, with_tf=False)
    t_end = _stamp(run.terminal.header)
    # The frames after the run's first cycle, up to the stop: the ticks between two of them
    # are the ones the servo's commands drive.
    during = [s for s in sorted(topics[SIM_STATUS], key=lambda s: _stamp(s.header))
              if run.t_start < _stamp(s.header) <= t_end]
    if not during:
        raise BagProblem("%s: no simulator status during the run" % path)
    last = during[-1]
    joints = sorted(topics[JOINT_STATES], key=lambda m: _stamp(m.header))
    joints = [m for m in joints if run.t_start <= _stamp(m.header) <= t_end + 1.0]
    steps = [max(abs(a - b) for a, b in zip(m1.position, m0.position)) for m0, m1 in zip(joints, joints[1:])]
    return ControllerFigures(
        bag=path, camera_latency=last.camera_latency,
        speed_scaling_min=min(s.speed_scaling for s in during),
        points_dropped=last.points_dropped, trajectories_dropped=last.trajectories_dropped,
        trajectories_rejected=last.trajectories_rejected,
        moving_share=float(np.mean([s.setpoint_moving_fraction for s in during])),
        max_setpoint_acceleration=max(s.max_setpoint_acceleration for s in during),
        max_joint_step=max(steps) if steps else 0.0, frames=len(during))

