"""Reads one trial's rosbag and recomputes its figures from the raw topics (no roscore).

Ground truth comes only from what the bag holds: the target's 3D point and branch
(/sim/pruning_points), the simulator's per-frame ground truth of the camera and pruner_tcp
poses, the arm's joint speed and, with wind, where the pruning points are at that moment
(/sim/ground_truth, stamped with each frame's capture time),
the contacts (/sim/contacts), the camera intrinsics (/camera/color/camera_info), the
tracked points and the servo states. The trial manager's own verdict (/eval/trial_result)
gives the outcome unless the bag shows a collision. A bag that misses a message of the run
on a topic the figures come from is refused (BagProblem naming the gaps): docs/evaluation.md.
"""
import dataclasses
import math
import os

import numpy as np
import rosbag
import rospy
from scipy.spatial.transform import Rotation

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
GROUND_TRUTH = "/sim/ground_truth"
TF = "/tf"
TF_STATIC = "/tf_static"
RECORDED_TOPICS = (TRIAL_START, TRIAL_RESULT, CAMERA_PREVIEW, CAMERA_INFO, TRACKED_POINTS,
                   SERVO_STATE, PRUNING_POINTS, JOINT_STATES, JOINT_COMMAND, CONTACTS,
                   SIM_STATUS, GROUND_TRUTH, TF, TF_STATIC)

WORLD_FRAME = "world"
CAMERA_FRAME = "camera_color_optical_frame"
TCP_FRAME = "pruner_tcp"
BLADE_FRAME = "shear_blade"  # z: the blade plane's normal (docs/interfaces.md, "Frames")
PHASE_NAMES = {0: "IDLE", 1: "ALIGNING", 2: "APPROACHING", 3: "REACHED", 4: "LOST", 5: "FAULT"}
ACTIVE_PHASES = (1, 2)
END_PHASES = (3, 5)  # REACHED, FAULT


class BagProblem(Exception):
    """A bag that cannot be analysed (truncated, corrupt, or missing what a trial needs)."""


class LockstepMiss(BagProblem):
    """A lockstep run in which some frame went on without the servo's answer (the simulator's
    lockstep_timeout ran out, on a loaded machine): the motion is not the deterministic one, so
    it is no result (docs/evaluation.md, "Identical reruns"); the trial manager runs it again."""

    def __init__(self, text, frames):
        super().__init__(text)
        self.frames = frames


@dataclasses.dataclass
class TrialSeries:
    """What the report plots for one trial: time [s from start] against the servo's view."""
    time: np.ndarray
    pixel_error: np.ndarray
    depth: np.ndarray
    previews: list            # [(stamp_sec, jpeg bytes)]
    tracked: dict             # stamp_sec -> (u, v, visible)
    # Joint states of the run without their /tf: robot_state_publisher's (its input queue is
    # short) and timing-dependent, so not a trial figure; nothing in the analysis reads /tf.
    tf_gaps: int = 0


def _stamp(header_or_time):
    stamp = getattr(header_or_time, "stamp", header_or_time)
    return stamp.to_sec()


def _cannot_read(path, error):
    return BagProblem("cannot read %s: %s: %s" % (path, type(error).__name__, error))


def _read_messages(path):
    """The recorded topics' messages of a bag; any failure to open or read it is a BagProblem."""
    # Exception, not a list of classes: a truncated or corrupt bag fails in rosbag, genpy or
    # the decompressors in many ways besides rosbag's own exceptions (genpy's
    # DeserializationError, a KeyError for an unknown connection id, struct.error,
    # IndexError, UnicodeDecodeError, MemoryError for a corrupt length, zlib/bz2/lz4
    # errors, ...), and every one of them means the same: this bag cannot be read.
    try:
        bag = rosbag.Bag(path)
    except Exception as error:
        raise _cannot_read(path, error) from error
    topics = {topic: [] for topic in RECORDED_TOPICS}
    checked = set()  # (topic, message class): the definition matched once, it matches for all
    try:
        for topic, message, _, connection in bag.read_messages(topics=list(RECORDED_TOPICS),
                                                               return_connection_header=True):
            if (topic, type(message)) in checked:
                topics[topic].append(message)
                continue
            # A corrupt message definition in a connection record still gives a class (rosbag
            # falls back to an empty one), whose messages lack the fields: its md5sum is not
            # the one the record holds.
            md5sum = connection.get("md5sum", b"*")
            md5sum = md5sum.decode("ascii", "replace") if isinstance(md5sum, bytes) else md5sum
            if md5sum != "*" and md5sum != message._md5sum:
                # rosbag keeps the class it built under that md5sum for every later bag of the
                # process: forgotten, or the good bags read after this one would get it too.
                cache = getattr(rosbag.bag, "_message_types", None)
                if isinstance(cache, dict) and cache.get(md5sum) is type(message):
                    del cache[md5sum]
                raise BagProblem("cannot read %s: the message definition of %s does not match its "
                                 "md5sum %s: a corrupt connection record" % (path, topic, md5sum))
            checked.add((topic, type(message)))
            topics[topic].append(message)
    except BagProblem:
        raise
    except Exception as error:  # as above
        raise _cannot_read(path, error) from error
    finally:
        bag.close()
    return topics


def _ns(header_or_time):
    """A stamp as integer nanoseconds: the key that pairs a frame's messages."""
    return getattr(header_or_time, "stamp", header_or_time).to_nsec()


def _in_frame(pose, point_world):
    """point_world expressed in the frame whose world pose is `pose` (geometry_msgs/Pose)."""
    q, t = pose.orientation, pose.position
    rotation = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    return rotation.T @ (np.asarray(point_world) - np.array([t.x, t.y, t.z]))


def _position(pose):
    return np.array([pose.position.x, pose.position.y, pose.position.z])


def _target(topics, target_id):
    """The target's recorded PruningPoint (position, branch, branch axis), or its position
    from the trial start message alone (no branch, no axis)."""
    for message in reversed(topics[PRUNING_POINTS]):
        for point in message.points:
            if point.id == target_id:
                return (np.array([point.position.x, point.position.y, point.position.z]),
                        point.branch_name, np.array([point.axis.x, point.axis.y, point.axis.z]))
    if topics[TRIAL_START]:
        p = topics[TRIAL_START][0].target_position
        return np.array([p.x, p.y, p.z]), "", None
    raise BagProblem("no ground-truth position for target %d" % target_id)


def _blade_in_tcp(topics):
    """The blade plane's normal in pruner_tcp (the z of BLADE_FRAME, from the bag's /tf_static),
    or None in a bag whose robot had no blade frame."""
    for message in topics[TF_STATIC]:
        for transform in message.transforms:
            if transform.header.frame_id == TCP_FRAME and transform.child_frame_id == BLADE_FRAME:
                q = transform.transform.rotation
                return Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()[:, 2]
    return None


def _cut_plane_error_deg(run, truth):
    """The angle between the blade plane and the desired cut plane [deg] in the frame of ground
    truth `truth` (the target branch's axis as the simulator placed it, the trial's cut_angle,
    world z up), NaN when the bag lacks the blade frame or the axis."""
    if run.blade_in_tcp is None or run.target_axis is None:
        return math.nan
    q = truth.tcp_pose.orientation
    blade = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix() @ run.blade_in_tcp
    cut_angle = getattr(run.start, "cut_angle", 0.0) if run.start is not None else 0.0
    return metrics.plane_angle_deg(
        blade, metrics.cut_plane_normal(run.target_axis, (0.0, 0.0, 1.0), cut_angle))


def _target_at(run, truth):
    """The target's position [m, world] at the capture of the frame whose ground truth is
    `truth`: with wind, the moving position the simulator recorded for that frame; in still
    air (no positions recorded, or a bag recorded before GroundTruth had the fields) its rest
    position."""
    ids = getattr(truth, "pruning_point_ids", ())
    for point_id, position in zip(ids, getattr(truth, "pruning_point_positions", ())):
        if point_id == run.target_id:
            return np.array([position.x, position.y, position.z])
    return run.target_world


def _hidden(run, truth):
    """Whether the target is hidden from the camera in the frame of ground truth `truth`: the
    simulator says so for the point its occluder crosses in front of (bags recorded before
    GroundTruth had the fields, and other points: not known, False)."""
    return (truth is not None and getattr(truth, "occluded_point_id", -1) == run.target_id
            and not truth.occluded_point_visible)


def _frame_period(stamps):
    """The camera's frame period [s]: the median interval of the stamps (0 with fewer than 2)."""
    return float(np.median(np.diff(stamps))) if len(stamps) > 1 else 0.0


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
    target_world: np.ndarray  # the target's rest position [m, world] (_target_at: at a frame)
    target_branch: str        # its branch's name in /sim/contacts
    target_axis: object       # its branch's axis at the cut (world, unit), or None
    blade_in_tcp: object      # the blade plane's normal in pruner_tcp, or None
    intrinsics: tuple         # (fx, fy, cx, cy)
    truth: dict               # capture stamp [ns] -> /sim/ground_truth of that frame
    t_start: float            # first ALIGNING / APPROACHING state
    terminal: object          # the state that ended the run (or the last one)
    last_running: object      # the run's last state with the servo not idle, or None


def _run_of(path, topics):
    """The run a trial bag holds."""
    if not topics[SERVO_STATE]:
        raise BagProblem("%s holds no %s message: not a trial bag, or cut short"
                         % (path, SERVO_STATE))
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
    last_running = next((s for s in reversed(after) if s.phase != 0), None)
    terminal = next((s for s in after if s.phase in END_PHASES),
                    last_running if last_running is not None else states[-1])
    target_world, target_branch, target_axis = _target(topics, target_id)
    return _Run(start=start, states=states, target_id=target_id, target_world=target_world,
                target_branch=target_branch, target_axis=target_axis,
                blade_in_tcp=_blade_in_tcp(topics), intrinsics=(k[0], k[4], k[2], k[5]),
                truth={_ns(m.header): m for m in topics[GROUND_TRUTH]}, t_start=t_start,
                terminal=terminal, last_running=last_running)


def _rest_frame(run):
    """The ground truth of the frame at which the arm has come to rest after the stop (the
    trial start's rule), or None when the bag ends before."""
    rule = run.start
    if rule is None or rule.rest_frames < 1:
        raise BagProblem("the trial start message holds no rest rule "
                         "(recorded by an older trial manager)")
    t_stop = _ns(run.terminal.header)
    after = [run.truth[stamp] for stamp in sorted(run.truth) if stamp >= t_stop]
    index = metrics.rest_index([m.max_joint_speed for m in after], rule.rest_speed,
                               rule.rest_frames)
    return None if index is None else after[index]


def _cut_stamp(run):
    """The moment [ns] the servo says its shear closed (ServoState.cut_stamp, set at the stop
    by a servo with motion compensation), or None: the cut waits for the arm to rest."""
    t_stop = _ns(run.terminal.header)
    for state in run.states:
        stamp = getattr(state, "cut_stamp", None)  # bags from before the field: None
        if _ns(state.header) >= t_stop and stamp is not None and _ns(stamp) > 0:
            return _ns(stamp)
    return None


def _error_at(run, stamp_ns):
    """|pruner_tcp - target| [m] at stamp_ns, both interpolated linearly between the two frames
    around it; None outside the frames recorded."""
    stamps = sorted(run.truth)
    i = int(np.searchsorted(stamps, stamp_ns))
    if not stamps or i >= len(stamps) or (i == 0 and stamps[0] != stamp_ns):
        return None
    after = run.truth[stamps[i]]
    before = run.truth[stamps[max(i - 1, 0)]]
    span = stamps[i] - stamps[max(i - 1, 0)]
    share = (stamp_ns - stamps[i - 1]) / span if span > 0 else 1.0

    def between(a, b):
        return (1.0 - share) * a + share * b
    tcp = between(_position(before.tcp_pose), _position(after.tcp_pose))
    target = between(_target_at(run, before), _target_at(run, after))
    return float(np.linalg.norm(tcp - target))


def _missing(expected, present, tolerance_ns=1000):
    """The stamps [ns] of `expected` with no stamp of `present` within tolerance_ns."""
    present = np.array(sorted(present), dtype=np.int64)
    missing = []
    for stamp in expected:
        i = np.searchsorted(present, stamp)
        near = [present[j] for j in (i - 1, i) if 0 <= j < len(present)]
        if not any(abs(int(p) - stamp) <= tolerance_ns for p in near):
            missing.append(stamp)
    return missing


def _lockstep_misses(run_status, all_status, t_end):
    """Frames of a lockstep run that went on without their answer: the growth of the simulator's
    missed_commands over the run's status messages and the first one after it (a frame's miss
    shows in the next frame's status)."""
    if run_status[0].mode != "lockstep":
        return 0
    after = [m for m in all_status if _ns(m.header) > t_end]
    last = min(after, key=lambda m: m.frame) if after else run_status[-1]
    return last.missed_commands - run_status[0].missed_commands


def _check_counts(path, topics, run, t_end):
    """Refuses a bag that misses a message of the run on a topic the figures come from (one
    servo state per cycle; per frame one status, ground truth, tracked points in lockstep,
    joint states and contacts at its publish time), and a lockstep run with a frame that went
    on without its answer (LockstepMiss); returns the number of joint states of the run without
    their /tf, which robot_state_publisher may drop (nothing here reads /tf)."""
    t_start, t_stop = _ns(rospy.Time.from_sec(run.t_start)), _ns(run.terminal.header)
    gaps = []
    cycles = [s.cycles for s in run.states if t_start <= _ns(s.header) <= t_stop]
    skipped = [(a, b) for a, b in zip(cycles, cycles[1:]) if b != a + 1]
    if skipped:
        gaps.append("%s: cycles %s"
                    % (SERVO_STATE, ", ".join("%d->%d" % pair for pair in skipped[:5])))
    status = sorted((m for m in topics[SIM_STATUS] if t_start <= _ns(m.header) <= t_end),
                    key=lambda m: m.frame)
    if not status:
        raise BagProblem("%s: no %s message during the run" % (path, SIM_STATUS))
    # First: a run out of lockstep also loses messages, and is no result whatever it recorded.
    missed = _lockstep_misses(status, topics[SIM_STATUS], t_end)
    if missed:
        raise LockstepMiss("%s: %d frame(s) of the run went on without the servo's answer "
                           "(the simulator's lockstep_timeout ran out): not the deterministic run"
                           % (path, missed), missed)
    frames = [m.frame for m in status]
    if frames != list(range(frames[0], frames[0] + len(frames))):
        gaps.append("%s: %d of frames %d-%d"
                    % (SIM_STATUS, frames[-1] - frames[0] + 1 - len(frames), frames[0], frames[-1]))
    captures = [_ns(m.header) for m in status]
    absent = [stamp for stamp in captures if stamp not in run.truth]
    if absent:
        gaps.append("%s: %d frames" % (GROUND_TRUTH, len(absent)))
    if status[0].mode == "lockstep":  # one tracked-points message per image (the lockstep's chain)
        tracked = [_ns(m.header) for m in topics[TRACKED_POINTS]]
        lost = _missing([stamp for stamp in captures if stamp <= t_stop], tracked)
        if lost:
            gaps.append("%s: %d frames" % (TRACKED_POINTS, len(lost)))
    latency_ns = int(round(status[-1].camera_latency * 1e9))
    published = [stamp + latency_ns for stamp in captures]  # joint states and contacts go out then
    joint_stamps = [_ns(m.header) for m in topics[JOINT_STATES]]
    for topic, stamps in ((JOINT_STATES, joint_stamps),
                          (CONTACTS, [_ns(m.header) for m in topics[CONTACTS]])):
        lost = _missing(published, stamps)
        if lost:
            gaps.append("%s: %d frames" % (topic, len(lost)))
    if gaps:
        raise BagProblem("%s has gaps in the run (messages lost in recording): %s"
                         % (path, "; ".join(gaps)))
    tf_stamps = [_ns(t.header) for m in topics[TF] for t in m.transforms[:1]]
    return len(_missing(published, tf_stamps))


def _contacts(topics, run, t_end):
    """(frames with an allowed shear contact, deepest allowed [m], forbidden contacts as
    {"link>object": deepest [m]}) during the run, from t_start to t_end [ns]."""
    shear_links = set(run.start.shear_links) if run.start is not None else set()
    t_start = _ns(rospy.Time.from_sec(run.t_start))
    shear_frames, deepest, forbidden = 0, 0.0, {}
    for message in topics[CONTACTS]:
        if not t_start <= _ns(message.header) <= t_end:
            continue
        allowed, bad = metrics.classify_contacts(
            [(c.robot_link, c.world_object, c.penetration) for c in message.contacts],
            run.target_branch, shear_links)
        if allowed:
            shear_frames += 1
            deepest = max([deepest] + [penetration for _, _, penetration in allowed])
        for link, world_object, penetration in bad:
            key = "%s>%s" % (link, world_object)
            forbidden[key] = max(forbidden.get(key, 0.0), penetration)
    return shear_frames, deepest, forbidden


def _last_frame_of_run(run):
    """[ns] The capture stamp of a run's last frame when the arm did not come to rest after a
    stop: the frame of its last servo state (the trial manager ended the trial on it and
    recorded the run up to it). The simulator may have rendered a frame or two more before the
    servo was stopped; how many depends on the machine's timing, and their joint states and
    contacts, a camera latency later, need not be in the bag (docs/evaluation.md, "Nothing
    dropped")."""
    last_truth = max(run.truth)
    if run.last_running is None:
        return last_truth
    return min(last_truth, _ns(run.last_running.header))


def analyse_bag(path, trial_index=0):
    """(TrialMetrics, TrialSeries) of one trial bag; raises BagProblem."""
    topics = _read_messages(path)
    run = _run_of(path, topics)
    start, states, target_id = run.start, run.states, run.target_id
    verdict = topics[TRIAL_RESULT][-1] if topics[TRIAL_RESULT] else None
    fx, fy, cx, cy = run.intrinsics
    t_start, terminal = run.t_start, run.terminal
    t_stop = _stamp(terminal.header)
    stop_truth = run.truth.get(_ns(terminal.header))
    if stop_truth is None:
        raise BagProblem("%s: no %s for the stop frame at %.3f s" % (path, GROUND_TRUTH, t_stop))
    rest_truth = _rest_frame(run)
    t_end = _ns(rest_truth.header) if rest_truth is not None else _last_frame_of_run(run)
    tf_gaps = _check_counts(path, topics, run, t_end)

    trial = metrics.TrialMetrics(trial=start.trial_index if start else trial_index,
                                 bag=os.path.basename(path))
    if start:
        trial.seed, trial.control_law, trial.tracker_backend = (start.seed, start.control_law,
                                                                start.tracker_backend)
    trial.target_id = target_id
    trial.outcome = verdict.outcome if verdict else PHASE_NAMES.get(terminal.phase, "UNKNOWN")
    trial.reason = verdict.reason if verdict else terminal.reason
    trial.cycles = sum(1 for s in states if t_start <= _stamp(s.header) <= t_stop)
    trial.duration_s = t_stop - t_start
    trial.final_depth = terminal.depth

    # Against the target where it is at that moment (with wind it moves with its branch).
    trial.e_pos_stop_mm = 1000.0 * float(np.linalg.norm(
        _position(stop_truth.tcp_pose) - _target_at(run, stop_truth)))
    if rest_truth is not None:
        trial.e_pos_mm = 1000.0 * float(np.linalg.norm(
            _position(rest_truth.tcp_pose) - _target_at(run, rest_truth)))
        trial.rest_drift_mm = 1000.0 * float(np.linalg.norm(
            _position(rest_truth.tcp_pose) - _position(stop_truth.tcp_pose)))
        trial.time_to_rest_s = _stamp(rest_truth.header) - t_stop
        trial.cut_plane_error_deg = _cut_plane_error_deg(run, rest_truth)
    cut_stamp = _cut_stamp(run)
    if cut_stamp is not None:
        error = _error_at(run, cut_stamp)
        if error is None:
            raise BagProblem("%s: no %s around the cut at %.3f s"
                             % (path, GROUND_TRUTH, cut_stamp * 1e-9))
        trial.e_pos_cut_mm, trial.cut_at = 1000.0 * error, "following"
    elif rest_truth is not None:
        trial.e_pos_cut_mm, trial.cut_at = trial.e_pos_mm, "rest"

    trial.shear_contacts, deepest, forbidden = _contacts(topics, run, t_end)
    trial.shear_penetration_mm = 1000.0 * deepest
    if forbidden:
        trial.collisions = " ".join(sorted(forbidden))
        trial.outcome = "COLLISION"
        trial.reason = "touched %s (deepest %.1f mm)" % (", ".join(sorted(forbidden)),
                                                         1000.0 * max(forbidden.values()))

    def true_pixel(stamp_ns):
        truth = run.truth.get(stamp_ns)
        return None if truth is None else metrics.project(
            _in_frame(truth.camera_pose, _target_at(run, truth)), fx, fy, cx, cy)

    tracked = {}
    tracker_errors = []
    run_frames = []  # (hidden, reported visible, error [px]) of the run's frames: occlusion
    # Scored from the run's first frame on: the frames before it were published before the
    # trial's pause, and whether they made it into the bag is a matter of timing.
    for message in sorted(topics[TRACKED_POINTS], key=lambda m: _stamp(m.header)):
        stamp = _stamp(message.header)
        point = _target_point(message, target_id)
        if point is None:
            continue
        tracked[stamp] = (point.u, point.v, point.visible)
        truth = true_pixel(_ns(message.header)) if t_start <= stamp <= t_stop else None
        error = None if truth is None else math.hypot(point.u - truth[0], point.v - truth[1])
        if error is not None and point.visible:
            tracker_errors.append(error)
        if t_start <= stamp <= t_stop:
            run_frames.append((_hidden(run, run.truth.get(_ns(message.header))),
                               point.visible, error))
        if stamp <= t_stop:
            trial.final_pixel_error_tracked = metrics.pixel_error(point.u, point.v, cx, cy)
    if tracker_errors:
        trial.mean_tracker_error = float(np.mean(tracker_errors))
    occlusion = metrics.occlusion_figures(run_frames)
    trial.occluded_frames = occlusion.occluded_frames
    trial.flagged_frames = occlusion.flagged_frames
    trial.lost_frames, trial.reacquired = occlusion.lost_frames, occlusion.reacquired
    trial.time_lost_s = occlusion.lost_frames * _frame_period(sorted(tracked))
    if start is not None:  # the simulator's projection when the target was chosen
        trial.initial_u, trial.initial_v = start.initial_u, start.initial_v
        trial.initial_offset_px = metrics.pixel_error(start.initial_u, start.initial_v, cx, cy)
    truth = true_pixel(_ns(terminal.header))
    if truth is not None:
        trial.final_pixel_error_true = metrics.pixel_error(truth[0], truth[1], cx, cy)

    series = TrialSeries(
        time=np.array([_stamp(s.header) - t_start for s in states]),
        pixel_error=np.array([s.pixel_error for s in states]),
        depth=np.array([s.depth for s in states]),
        previews=[(_stamp(m.header), bytes(m.data)) for m in topics[CAMERA_PREVIEW]],
        tracked=tracked, tf_gaps=tf_gaps)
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
        pose = run.truth.get(_ns(message.header))
        truth = (metrics.project(_in_frame(pose.camera_pose, _target_at(run, pose)), *intrinsics)
                 if pose else None)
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
    run = _run_of(path, topics)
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
    steps = [max(abs(a - b) for a, b in zip(m1.position, m0.position))
             for m0, m1 in zip(joints, joints[1:])]
    return ControllerFigures(
        bag=path, camera_latency=last.camera_latency,
        speed_scaling_min=min(s.speed_scaling for s in during),
        points_dropped=last.points_dropped, trajectories_dropped=last.trajectories_dropped,
        trajectories_rejected=last.trajectories_rejected,
        moving_share=float(np.mean([s.setpoint_moving_fraction for s in during])),
        max_setpoint_acceleration=max(s.max_setpoint_acceleration for s in during),
        max_joint_step=max(steps) if steps else 0.0, frames=len(during))
