#!/usr/bin/env python3
"""rostest checker for the whole pipeline under the trial manager (tests/*.test).

~scenario:
  full_trial      trial 0 must reach its target with E_pos < ~max_e_pos_mm, and the report
                  must be written from the bags of all ~trials trials.
  tracker_killed  the tracker is killed while trial 0 approaches: the arm completes its last
                  command and then holds still, trial 0 ends as LOST (the respawned tracker
                  no longer tracks its target), and the respawned tracker serves trial 1 to
                  REACHED (the campaign goes on).
  driver_like     the simulator as strict as ur_robot_driver (its topics and controller rules,
                  camera latency ~camera_latency): speed scaling drops to 0.5 for
                  ~slow_frames frames once trial 0 approaches; the trial must still reach its
                  target with E_pos < ~max_e_pos_mm, no trajectory point dropped or rejected,
                  no joint faster than ~max_joint_velocity between frames.
  windy_cut       wind and motion compensation: after its stop the servo goes on moving the
                  arm (it follows the target) until the cut it decides and then states in
                  every servo state (cut_closing_time or more after the stop), and then only
                  holds; trial 0
                  reaches its target, its cut is "following" and E_pos at the cut is below
                  ~max_e_pos_cut_mm.
  cut_orientation the servo turns the blade onto the cut plane: trial 0 reaches its target
                  with E_pos < ~max_e_pos_mm and the blade plane within
                  ~max_cut_plane_error_deg of the cut plane at rest (the analysis, from the
                  simulator's branch axis); the servo's own estimate of that angle starts far
                  off (> 10 deg), and the camera turned (angular twists were commanded).
  tree_cuts       cuts_per_tree 3 on one tree: three points reached, cut within 5 mm and gone
                  from the simulator's ground truth, every retreat back at the view pose
                  without a contact, and the tree report written.
"""
import json
import math
import os
import time
import unittest

import rosnode
import rospy
from pruning_msgs.msg import PruningPoints, ServoState, SimStatus
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from trajectory_msgs.msg import JointTrajectory

RESULT_WAIT = 240.0  # [s wall] for the trials to finish


def wait_for(predicate, timeout, what):
    deadline = time.time() + timeout
    while time.time() < deadline and not rospy.is_shutdown():
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise AssertionError("timed out after %.0f s waiting for %s" % (timeout, what))


def load_trial(run_dir, index):
    path = os.path.join(run_dir, "trials", "trial_%03d.json" % index)
    if not os.path.exists(path):
        return None
    with open(path) as stream:
        return json.load(stream)


class CampaignCheck(unittest.TestCase):
    def setUp(self):
        self.run_dir = rospy.get_param("~run_dir")
        self.states = []
        self.joints = []
        rospy.Subscriber("/servo/state", ServoState, self.states.append)
        rospy.Subscriber("/joint_states", JointState, self.joints.append)
        self.commands = []
        rospy.Subscriber("/scaled_pos_joint_traj_controller/command", JointTrajectory,
                         self.commands.append)

    def _at_rest(self):
        """The last two joint states are equal: the arm has stopped."""
        if len(self.joints) < 2:
            return False
        return max(abs(a - b)
                   for a, b in zip(self.joints[-1].position, self.joints[-2].position)) < 1e-9

    def test_scenario(self):
        getattr(self, "check_" + rospy.get_param("~scenario"))()

    def check_full_trial(self):
        result = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        self.assertEqual(result["outcome"], "REACHED", "trial 0: %s" % result)
        self.assertNotIn("analysis_problem", result)  # e.g. a bag with gaps: refused
        self.assertLess(result["e_pos_mm"], rospy.get_param("~max_e_pos_mm", 10.0), result)
        trials = rospy.get_param("~trials", 1)
        report = os.path.join(self.run_dir, "report", "report.md")
        wait_for(lambda: os.path.exists(report), RESULT_WAIT, report)
        with open(os.path.join(self.run_dir, "report", "summary.json")) as stream:
            summary = json.load(stream)
        self.assertEqual(summary["total_trials"], trials)
        results = [load_trial(self.run_dir, index) for index in range(trials)]
        reached = [r["e_pos_mm"] for r in results if r["outcome"] == "REACHED"]
        self.assertEqual(summary["reached"], len(reached))
        self.assertAlmostEqual(summary["mean_ee_error_mm"], sum(reached) / len(reached), places=6)

    def check_tree_cuts(self):
        """Several cuts on one tree (cuts_per_tree 3): each point reached, cut within 5 mm,
        gone from the world, the arm back at the view pose without touching anything else."""
        points = []
        rospy.Subscriber("/sim/pruning_points", PruningPoints, points.append)
        result = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        self.assertEqual(result["outcome"], "DONE", result)
        self.assertEqual((result["attempted"], result["succeeded"], result["collisions"]),
                         (3, 3, 0), result)
        cut_ids = [cut["point_id"] for cut in result["cuts"]]
        self.assertEqual(len(set(cut_ids)), 3, result)
        for cut in result["cuts"]:
            self.assertEqual(cut["outcome"], "REACHED", cut)
            self.assertTrue(cut["closed"], cut)
            self.assertLess(cut["e_pos_cut_mm"], 5.0, cut)
            self.assertEqual(cut["retreat_contacts"], [], cut)
            self.assertTrue(os.path.exists(cut["bag"]), cut)
        wait_for(lambda: points, 10.0, "/sim/pruning_points")
        self.assertFalse(set(cut_ids) & {p.id for p in points[-1].points},
                         "cut points are still in the simulator's ground truth")
        report = os.path.join(self.run_dir, "report", "trees.md")
        wait_for(lambda: os.path.exists(report), 30.0, report)
        with open(report) as stream:
            self.assertIn("**3 (100.0 % of the reachable)**", stream.read())

    def check_driver_like(self):
        statuses, scaling_seen = [], []
        rospy.Subscriber("/sim/status", SimStatus, statuses.append)
        rospy.Subscriber("/speed_scaling_factor", Float64, lambda m: scaling_seen.append(m.data))
        slow = rospy.Publisher("/sim/set_speed_scaling", Float64, queue_size=1, latch=True)
        wait_for(lambda: any(s.phase == ServoState.APPROACHING for s in self.states), 120.0,
                 "trial 0 to start approaching")
        slow.publish(Float64(0.5))
        start = len(statuses)
        wait_for(lambda: len(statuses) >= start + rospy.get_param("~slow_frames", 30), 60.0,
                 "slow frames")
        slow.publish(Float64(1.0))
        result = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        self.assertEqual(result["outcome"], "REACHED", "trial 0: %s" % result)
        self.assertNotIn("analysis_problem", result)  # e.g. a bag with gaps: refused
        self.assertLess(result["e_pos_mm"], rospy.get_param("~max_e_pos_mm", 2.0), result)
        self.assertIn(0.5, scaling_seen, "the speed scaling never reached 0.5")
        latency = rospy.get_param("~camera_latency")
        run = [s for s in statuses if s.seed == statuses[-1].seed]  # this trial's frames
        self.assertTrue(run, "no simulator status")
        self.assertTrue(all(abs(s.camera_latency - latency) < 1e-9 for s in run))
        self.assertTrue(any(s.speed_scaling == 0.5 for s in run))
        last = run[-1]
        self.assertGreater(last.trajectories_accepted, 30)
        self.assertEqual(last.points_dropped, 0, "the controller dropped trajectory points")
        self.assertEqual(last.trajectories_dropped, 0)
        self.assertEqual(last.trajectories_rejected, 0)
        limit = rospy.get_param("~max_joint_velocity") / 30.0
        active = [s.header.stamp.to_sec() for s in self.states
                  if s.phase in (ServoState.ALIGNING, ServoState.APPROACHING)]
        steps = [max(abs(a - b) for a, b in zip(m1.position, m0.position))
                 for m0, m1 in zip(self.joints, self.joints[1:])
                 if active[0] <= m0.header.stamp.to_sec() <= active[-1] + 1.0]
        self.assertLessEqual(max(steps), limit + 1e-9,
                             "a joint moved faster than the servo's limit")

    def check_windy_cut(self):
        result = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        self.assertEqual(result["outcome"], "REACHED", "trial 0: %s" % result)
        self.assertNotIn("analysis_problem", result)
        self.assertEqual(result["cut_at"], "following", result)
        self.assertLess(result["e_pos_cut_mm"], rospy.get_param("~max_e_pos_cut_mm"), result)
        stopped = [s for s in self.states if s.phase == ServoState.REACHED]
        self.assertTrue(stopped, "no REACHED state")
        decided = [s.cut_stamp for s in stopped if not s.cut_stamp.is_zero()]
        self.assertTrue(decided, "no servo state states the cut")
        cut = decided[0]
        self.assertTrue(all(stamp == cut for stamp in decided), "one cut per run")
        closing = rospy.get_param("/visp_servo/motion_compensation/cut_closing_time")
        self.assertGreater(cut.to_sec(), stopped[0].header.stamp.to_sec() + closing - 1e-6,
                           "the cut comes at least cut_closing_time after the stop's clock")
        # Cycles that moved the arm after the stop (a commanded camera twist): the following,
        # before the cut only (a state's stamp is its image's, one latency before its cycle).

        def moved(state):
            twist = state.camera_twist.linear
            return abs(twist.x) + abs(twist.y) + abs(twist.z) > 0.0
        self.assertTrue(any(moved(s) for s in stopped), "the arm did not follow after the stop")
        self.assertEqual([s.header.stamp.to_sec() for s in stopped
                          if moved(s) and s.header.stamp >= cut], [],
                         "the arm was driven after the cut")

    def check_cut_orientation(self):
        result = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        self.assertEqual(result["outcome"], "REACHED", "trial 0: %s" % result)
        self.assertNotIn("analysis_problem", result)
        self.assertLess(result["e_pos_mm"], rospy.get_param("~max_e_pos_mm"), result)
        self.assertLess(result["cut_plane_error_deg"],
                        rospy.get_param("~max_cut_plane_error_deg"), result)
        believed = [math.degrees(s.cut_plane_error) for s in self.states
                    if math.isfinite(s.cut_plane_error)]
        self.assertTrue(believed, "the servo never estimated the branch axis")
        self.assertGreater(believed[0], 10.0, "the start pose was already aligned: no test")
        self.assertLess(believed[-1], 1.0, believed[-5:])

        def turned(state):
            twist = state.camera_twist.angular
            return abs(twist.x) + abs(twist.y) + abs(twist.z) > 0.0
        self.assertTrue(any(turned(s) for s in self.states), "the camera never turned")

    def check_tracker_killed(self):
        wait_for(lambda: any(s.phase == ServoState.APPROACHING for s in self.states), 120.0,
                 "trial 0 to start approaching")
        wait_for(lambda: len(self.joints) > 5, 30.0, "joint states")
        killed, failed = rosnode.kill_nodes(["/tracker_node"])
        self.assertEqual(failed, [], "could not kill the tracker")
        commands_at_kill = len(self.commands)
        # The arm completes the last command it was given (as a real controller does), comes
        # to rest, and must then stay there: no command after the kill may move it.
        wait_for(lambda: self._at_rest(), 60.0, "the arm to come to rest after the kill")
        settle = len(self.joints)
        reference = list(self.joints[-1].position)
        wait_for(lambda: len(self.joints) >= settle + 15, 60.0, "15 more frames")
        drift = max(abs(a - b) for message in self.joints[settle:]
                    for a, b in zip(message.position, reference))
        self.assertLess(drift, 1e-6, "the arm moved %.2e rad after the tracker died" % drift)
        self.assertGreater(len(self.commands), commands_at_kill,
                           "the servo stopped answering frames")
        first = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        # The respawned tracker has no query of trial 0: the servo no longer finds its target
        # in the tracked points and the trial ends as LOST.
        self.assertEqual(first["outcome"], "LOST", first)
        self.assertIn("not in the tracked points", first["reason"])
        # The campaign goes on, and the respawned tracker serves trial 1 to its end.
        second = wait_for(lambda: load_trial(self.run_dir, 1), RESULT_WAIT, "trial_001.json")
        self.assertEqual(second["outcome"], "REACHED", second)


if __name__ == "__main__":
    import rostest
    rospy.init_node("check_campaign")
    rostest.rosrun("pruning_eval", "campaign_check", CampaignCheck)
