"""The trial protocol without ROS (docs/evaluation.md, "A trial"): the seeded start views, the
choice of world and view, and the watcher that turns the servo's states and the simulator's
frames into the trial's outcome. The trial manager node only wires topics and services to it.
"""
import dataclasses
import random

from pruning_eval import campaign_config, metrics, target_selection

# Servo phases, as pruning_msgs/ServoState numbers them (kept here so that the module needs no
# ROS; test_trial_protocol.py checks them against the message).
IDLE, ALIGNING, APPROACHING, REACHED, LOST, FAULT = range(6)


class NoTarget(Exception):
    """No world and view of the trial has an eligible target."""


def start_pose(base_pose, jitter, base_seed, trial_index, view):
    """(joint names, positions) of start view `view` of a trial: the simulator's start pose
    `base_pose` (joint name -> rad) with a uniform jitter of half range `jitter` (sorted
    (joint name, half range) pairs), seeded by the base seed, the trial and the view. View 0
    is the start pose itself, sent as ([], []) (the simulator's own)."""
    if view == 0 or not jitter:
        return [], []
    rng = random.Random(base_seed * 7919 + trial_index * 101 + view)
    half_ranges = dict(jitter)
    names, positions = [], []
    for name, position in sorted(base_pose.items()):
        names.append(name)
        positions.append(float(position) + rng.uniform(-half_ranges.get(name, 0.0),
                                                       half_ranges.get(name, 0.0)))
    return names, positions


def choose_world(config, trial_index, look):
    """(seed, view) the trial runs on: over the trial's own world seeds and up to
    view_attempts start views each, the one whose eligible target lies nearest to the trial's
    image cell, stopping at the first within good_enough_px. look(seed, view) resets the
    simulator there and returns its candidates (target_selection.Candidate). Raises NoTarget."""
    rules = config.selection
    best = None  # (distance to the cell, seed, view)
    seeds = campaign_config.world_seeds(config.base_seed, trial_index, config.seed_attempts)
    for seed in seeds:
        for view in range(config.view_attempts):
            chosen = target_selection.choose_target(look(seed, view), trial_index, rules)
            if chosen is None:
                continue
            distance = target_selection.distance_to_cell(chosen, trial_index, rules)
            if best is None or distance < best[0]:
                best = (distance, seed, view)
            if distance <= config.good_enough_px:
                break
        if best is not None and best[0] <= config.good_enough_px:
            break
    if best is None:
        raise NoTarget("no visible, reachable target %g-%g px from the centre in %d worlds"
                       % (rules.min_offset_px, rules.max_offset_px, config.seed_attempts))
    return best[1], best[2]


@dataclasses.dataclass(frozen=True)
class EndRules:
    """When a run ends (trial_manager.yaml): simulated seconds and rad/s."""

    trial_timeout: float
    lost_grace: float
    rest_speed: float
    rest_frames: int
    rest_timeout: float

    @classmethod
    def of(cls, config):
        return cls(config.trial_timeout, config.lost_grace, config.rest_speed,
                   config.rest_frames, config.rest_timeout)


def _seconds(later_ns, earlier_ns):
    return (later_ns - earlier_ns) * 1e-9


class OutcomeWatcher:
    """The outcome of one run, from messages only. Feed it every servo state (on_state) and
    every frame's ground truth (on_frame), in any interleaving; outcome() is None while the
    run goes on, else (outcome, reason). Times are the messages' stamps in integer nanoseconds
    (exact, as ROS stamps them), so the outcome does not depend on when the node looks.

    - FAULT ends the run at once; LOST for longer than lost_grace ends it as LOST;
    - REACHED starts the wait for rest: every |joint velocity| < rest_speed for rest_frames
      frames from the stop frame on gives REACHED (the analysis finds the same frame in the
      bag); not at rest rest_timeout after REACHED: TIMEOUT;
    - no end trial_timeout after the start: TIMEOUT;
    - messages stamped before start_time belong to an earlier run and are ignored.
    """

    def __init__(self, rules, start_time):
        self.rules = rules
        self.start_time = start_time
        self.last_state_stamp = None  # stamp of the newest servo state
        self.stop_stamp = None  # the REACHED frame's stamp
        self._reached_reason = ""
        self._lost_since = None
        self._latest = start_time  # newest stamp seen (the simulated clock of the run)
        # (stamp, max joint speed) of the run's frames; the stop frame's may come before the
        # REACHED state that names it, so all are kept and rest_stamp takes those from the stop.
        self._frames = []
        self._ended = None

    def on_state(self, phase, reason, stamp):
        """A servo state: its phase (the numbers above), reason and stamp [ns]. States older
        than the run's start (an earlier run's, delivered late) are ignored."""
        if self._ended or stamp < self.start_time:
            return
        self.last_state_stamp = stamp
        self._latest = max(self._latest, stamp)
        if phase == REACHED:
            if self.stop_stamp is None:
                self.stop_stamp = stamp
                self._reached_reason = reason
        elif phase == FAULT:
            self._ended = ("FAULT", reason)
        elif phase == LOST:
            if self._lost_since is None:
                self._lost_since = stamp
            if _seconds(stamp, self._lost_since) > self.rules.lost_grace:
                self._ended = ("LOST", reason)
        else:
            self._lost_since = None

    def on_frame(self, stamp, max_joint_speed):
        """A frame's ground truth: its capture stamp [ns] and the largest joint speed [rad/s]."""
        if stamp < self.start_time:
            return
        self._latest = max(self._latest, stamp)
        self._frames.append((stamp, max_joint_speed))

    def rest_stamp(self):
        """The capture stamp [ns] of the frame at which the arm is at rest after the stop, or
        None."""
        if self.stop_stamp is None:
            return None
        frames = sorted(frame for frame in self._frames if frame[0] >= self.stop_stamp)
        index = metrics.rest_index([speed for _, speed in frames], self.rules.rest_speed,
                                   self.rules.rest_frames)
        return None if index is None else frames[index][0]

    def outcome(self):
        """None while the run goes on, else (outcome, reason)."""
        if self._ended:
            return self._ended
        if self.stop_stamp is not None:
            if self.rest_stamp() is not None:
                self._ended = ("REACHED", self._reached_reason)
            elif _seconds(self._latest, self.stop_stamp) > self.rules.rest_timeout:
                self._ended = ("TIMEOUT", "the arm did not come to rest (joint speeds < %g rad/s "
                               "for %d frames) within %.1f s of REACHED"
                               % (self.rules.rest_speed, self.rules.rest_frames,
                                  self.rules.rest_timeout))
        if not self._ended and _seconds(self._latest, self.start_time) > self.rules.trial_timeout:
            self._ended = ("TIMEOUT", "no end after %.1f s simulated" % self.rules.trial_timeout)
        return self._ended
