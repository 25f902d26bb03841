#!/usr/bin/env python3
"""rostest checker for the whole pipeline under the trial manager (tests/*.test).

~scenario:
  full_trial      trial 0 must reach its target with E_pos < ~max_e_pos_mm, and the report
                  must be written from the bags of all ~trials trials.
  tracker_killed  the tracker is killed while trial 0 approaches: the arm completes its last
                  command and then holds still, trial 0 fails cleanly, and trial 1 still runs
                  (the campaign goes on).
"""
import json
import os
import time
import unittest

import rosnode
import rospy
from pruning_msgs.msg import ServoState
from sensor_msgs.msg import JointState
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
        rospy.Subscriber("/scaled_pos_joint_traj_controller/command", JointTrajectory, self.commands.append)

    def _at_rest(self):
        """The last two joint states are equal: the arm has stopped."""
        if len(self.joints) < 2:
            return False
        return max(abs(a - b) for a, b in zip(self.joints[-1].position, self.joints[-2].position)) < 1e-9

    def test_scenario(self):
        getattr(self, "check_" + rospy.get_param("~scenario"))()

    def check_full_trial(self):
        result = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        self.assertEqual(result["outcome"], "REACHED", "trial 0: %s" % result)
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
        drift = max(abs(a - b) for message in self.joints[settle:] for a, b in zip(message.position, reference))
        self.assertLess(drift, 1e-6, "the arm moved %.2e rad after the tracker died" % drift)
        self.assertGreater(len(self.commands), commands_at_kill, "the servo stopped answering frames")
        first = wait_for(lambda: load_trial(self.run_dir, 0), RESULT_WAIT, "trial_000.json")
        self.assertNotEqual(first["outcome"], "REACHED", first)
        second = wait_for(lambda: load_trial(self.run_dir, 1), RESULT_WAIT, "trial_001.json")
        self.assertIn("outcome", second)  # the campaign went on and recorded trial 1


if __name__ == "__main__":
    import rostest
    rospy.init_node("check_campaign")
    rostest.rosrun("pruning_eval", "campaign_check", CampaignCheck)
