"""The trial protocol without ROS: start views, world choice, the outcome watcher."""
import math

import pytest
from pruning_description.urdf_builder import ARM_JOINTS

from pruning_eval import campaign_config, trial_protocol
from pruning_eval.target_selection import (Candidate, SelectionRules, distance_to_cell,
                                           preferred_cell)
from pruning_eval.trial_protocol import (ALIGNING, APPROACHING, FAULT, LOST, REACHED, EndRules,
                                         NoTarget, OutcomeWatcher)

BASE_POSE = dict(zip(ARM_JOINTS, (0.1, -1.2, 1.5, -1.9, -1.57, 0.0)))
JITTER = (("shoulder_pan_joint", 0.25), ("wrist_1_joint", 0.18))
RULES = EndRules(trial_timeout=30.0, lost_grace=2.0, rest_speed=0.002, rest_frames=5,
                 rest_timeout=3.0)
DT = 1.0 / 30
NS = 1e9


def test_phase_numbers_are_those_of_the_servo_state_message():
    msg = pytest.importorskip("pruning_msgs.msg")
    state = msg.ServoState
    assert (trial_protocol.IDLE, ALIGNING, APPROACHING, REACHED, LOST, FAULT) == (
        state.IDLE, state.ALIGNING, state.APPROACHING, state.REACHED, state.LOST, state.FAULT)


def test_start_views_are_seeded_jitters_of_the_given_pose():
    assert trial_protocol.start_pose(BASE_POSE, JITTER, 1000, 3, 0) == ([], [])
    names, positions = trial_protocol.start_pose(BASE_POSE, JITTER, 1000, 3, 2)
    assert names == sorted(BASE_POSE)
    pose = dict(zip(names, positions))
    assert abs(pose["shoulder_pan_joint"] - 0.1) <= 0.25
    assert abs(pose["wrist_1_joint"] + 1.9) <= 0.18
    assert pose["elbow_joint"] == 1.5, "a joint without jitter keeps its start position"
    assert pose != BASE_POSE
    again = trial_protocol.start_pose(BASE_POSE, JITTER, 1000, 3, 2)
    assert again == (names, positions), "the same trial and view give the same pose"
    assert trial_protocol.start_pose(BASE_POSE, JITTER, 1000, 3, 1) != (names, positions)
    assert trial_protocol.start_pose(BASE_POSE, JITTER, 1001, 3, 2) != (names, positions)


def config(**changes):
    params = {"run_dir": "/tmp/unused", "view_attempts": 3, "seed_attempts": 3,
              "good_enough_px": 60.0}
    params.update(changes)
    return campaign_config.load_campaign_config(params)


def cell_point(trial_index, offset_px, point_id=1):
    """A candidate offset_px to the right of the centre of the trial's preferred cell."""
    rules = SelectionRules()
    angle, distance = preferred_cell(trial_index, rules)
    u = rules.image_width / 2.0 + distance * math.cos(angle) + offset_px
    v = rules.image_height / 2.0 + distance * math.sin(angle)
    candidate = Candidate(point_id=point_id, u=u, v=v)
    assert distance_to_cell(candidate, trial_index, rules) == pytest.approx(offset_px)
    return candidate


def test_choose_world_takes_the_first_view_near_enough_to_the_cell():
    looked = []
    near = cell_point(0, 10.0)

    def look(seed, view):
        looked.append((seed, view))
        return [near] if view == 1 else [cell_point(0, 100.0)]

    assert trial_protocol.choose_world(config(), 0, look) == (1000, 1)
    assert looked == [(1000, 0), (1000, 1)], "stops at the first view within good_enough_px"


def test_choose_world_keeps_the_nearest_when_none_is_near_enough():
    distances = {(1000, 0): 150.0, (1000, 1): 90.0, (1000, 2): 120.0}

    def look(seed, view):
        return [cell_point(0, distances[(seed, view)])] if (seed, view) in distances else []

    assert trial_protocol.choose_world(config(), 0, look) == (1000, 1)


def test_choose_world_falls_back_to_the_trial_s_own_seeds_then_gives_up():
    fallback = campaign_config.world_seeds(1000, 4, 3)[1]

    def look(seed, view):
        return [cell_point(4, 5.0)] if seed == fallback else []

    assert trial_protocol.choose_world(config(), 4, look) == (fallback, 0)
    with pytest.raises(NoTarget, match="in 3 worlds"):
        trial_protocol.choose_world(config(), 4, lambda seed, view: [])


def ns(seconds):
    return int(round(seconds * NS))


def run_to_stop(watcher, stop_frame, t0=100.0):
    """States and frames of a run that stops at frame stop_frame; per frame, the ground
    truth arrives before the servo's state (as in lockstep). Returns the stop time [s]."""
    for k in range(stop_frame):
        watcher.on_frame(ns(t0 + k * DT), 0.3)
        watcher.on_state(APPROACHING, "", ns(t0 + k * DT))
        assert watcher.outcome() is None
    stop = t0 + stop_frame * DT
    watcher.on_frame(ns(stop), 0.0005)  # the stop frame itself may already be at rest
    watcher.on_state(REACHED, "stop depth reached", ns(stop))
    return stop


def test_reached_ends_at_rest_counting_the_stop_frame():
    watcher = OutcomeWatcher(RULES, start_time=ns(100.0))
    stop = run_to_stop(watcher, 50)
    assert watcher.outcome() is None, "not at rest yet"
    for k in range(1, 4):
        watcher.on_frame(ns(stop + k * DT), 0.001)
        watcher.on_state(REACHED, "stop depth reached", ns(stop + k * DT))
        assert watcher.outcome() is None
    watcher.on_frame(ns(stop + 4 * DT), 0.001)  # the fifth quiet frame, the stop frame included
    assert watcher.outcome() == ("REACHED", "stop depth reached")
    assert watcher.rest_stamp() == ns(stop + 4 * DT)
    assert watcher.stop_stamp == ns(stop)


def test_a_moving_frame_restarts_the_rest_count_and_a_late_rest_is_a_timeout():
    watcher = OutcomeWatcher(RULES, start_time=ns(100.0))
    stop = run_to_stop(watcher, 30)
    speeds = [0.001, 0.001, 0.01, 0.001, 0.001, 0.001, 0.001]  # the third still moves
    for k, speed in enumerate(speeds, start=1):
        watcher.on_frame(ns(stop + k * DT), speed)
    assert watcher.rest_stamp() is None, "four quiet frames after the moving one"
    watcher.on_frame(ns(stop + 8 * DT), 0.001)
    assert watcher.rest_stamp() == ns(stop + 8 * DT)
    slow = OutcomeWatcher(RULES, start_time=ns(100.0))
    stop = run_to_stop(slow, 30)
    k = 1
    while slow.outcome() is None:
        slow.on_frame(ns(stop + k * DT), 0.05)
        k += 1
    outcome, reason = slow.outcome()
    assert outcome == "TIMEOUT" and "did not come to rest" in reason
    assert (k - 1) * DT == pytest.approx(RULES.rest_timeout + DT, abs=DT)


def test_an_earlier_run_s_late_states_are_ignored():
    watcher = OutcomeWatcher(RULES, start_time=ns(2000.0))
    watcher.on_state(REACHED, "the previous trial's stop", ns(1007.0))
    watcher.on_frame(ns(1007.0), 0.0)
    assert watcher.outcome() is None and watcher.stop_stamp is None
    watcher.on_state(ALIGNING, "", ns(2000.0 + DT))
    assert watcher.last_state_stamp == ns(2000.0 + DT)


def test_fault_ends_at_once_and_nothing_after_it_changes_the_outcome():
    watcher = OutcomeWatcher(RULES, start_time=0)
    watcher.on_state(ALIGNING, "", ns(0.0))
    watcher.on_state(FAULT, "IK failed 3 cycles in a row", ns(DT))
    assert watcher.outcome() == ("FAULT", "IK failed 3 cycles in a row")
    watcher.on_state(REACHED, "later", ns(2 * DT))
    assert watcher.outcome() == ("FAULT", "IK failed 3 cycles in a row")


def test_lost_ends_the_run_after_its_grace_unless_the_target_comes_back():
    watcher = OutcomeWatcher(RULES, start_time=0)
    for k in range(int(1.5 / DT)):
        watcher.on_state(LOST, "target lost", ns(k * DT))
    watcher.on_state(ALIGNING, "", ns(1.5))  # seen again: the grace starts over
    for k in range(int(1.5 / DT)):
        watcher.on_state(LOST, "target lost", ns(2.0 + k * DT))
    assert watcher.outcome() is None
    k = 0
    while watcher.outcome() is None:
        watcher.on_state(LOST, "target lost: invisible", ns(4.0 + k * DT))
        k += 1
    assert watcher.outcome() == ("LOST", "target lost: invisible")
    assert 4.0 + (k - 1) * DT - 2.0 > RULES.lost_grace


def test_a_run_without_end_times_out_on_the_simulated_clock():
    watcher = OutcomeWatcher(RULES, start_time=ns(10.0))
    watcher.on_frame(ns(10.0 + 29.9), 0.3)
    assert watcher.outcome() is None
    watcher.on_frame(ns(10.0 + 30.1), 0.3)
    assert watcher.outcome() == ("TIMEOUT", "no end after 30.0 s simulated")
