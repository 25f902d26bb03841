#!/usr/bin/env python3
"""rostest checker (tests/bad_query.test): bad queries are refused and nothing moves
(docs/bad_input.md)."""
import math
import time
import unittest

import rospy
from pruning_msgs.msg import TrackedPoints, TrackerQuery
from pruning_msgs.srv import AddTrackerQuery, StartServo
from sensor_msgs.msg import JointState


class BadQueryCheck(unittest.TestCase):
    def setUp(self):
        self.joints = []
        self.tracked = []
        rospy.Subscriber("/joint_states", JointState, self.joints.append)
        rospy.Subscriber("/tracker/points", TrackedPoints, self.tracked.append)
        rospy.wait_for_service("/tracker/add_query", 60.0)
        rospy.wait_for_service("/servo/start", 60.0)
        self.add_query = rospy.ServiceProxy("/tracker/add_query", AddTrackerQuery)
        self.start_servo = rospy.ServiceProxy("/servo/start", StartServo)

    def wait_frames(self, count):
        goal = len(self.joints) + count
        deadline = time.time() + 60.0
        while len(self.joints) < goal and time.time() < deadline:
            time.sleep(0.02)
        self.assertGreaterEqual(len(self.joints), goal, "the simulator stopped publishing")

    def query(self, action=TrackerQuery.ADD, id=1, u=320.0, v=240.0):
        message = TrackerQuery(action=action, id=id, u=u, v=v)
        message.header.stamp = rospy.Time.now()
        return self.add_query(query=message)

    def test_bad_queries_are_refused_and_the_arm_holds(self):
        self.wait_frames(3)
        before = list(self.joints[-1].position)
        for label, response in (("NaN", self.query(u=math.nan)),
                                ("outside", self.query(u=700.0, v=100.0)),
                                ("negative", self.query(u=-1.0)),
                                ("unknown id", self.query(action=TrackerQuery.REMOVE, id=99))):
            self.assertFalse(response.accepted, label)
            self.assertTrue(response.message, "%s: refused without a message" % label)
        # A servo run on a query the tracker does not have must hold the arm (LOST).
        self.start_servo(target_id=42, control_law="")
        self.wait_frames(30)
        drift = max(abs(a - b) for a, b in zip(self.joints[-1].position, before))
        self.assertLess(drift, 1e-6, "the arm moved %.2e rad on bad input" % drift)
        self.assertTrue(self.tracked and all(len(m.points) == 0 for m in self.tracked[-10:]),
                        "the tracker should still answer every frame, with no point")


if __name__ == "__main__":
    import rostest
    rospy.init_node("check_bad_query")
    rostest.rosrun("pruning_eval", "bad_query_check", BadQueryCheck)
