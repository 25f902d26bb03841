#!/usr/bin/env python3
"""rostest checker: tracker_node with backend cotracker3 (random weights, tiny resolution).

Saves a randomly initialised state dict as a checkpoint, starts tracker_node on it (strict
load, weights_only) and drives it in lockstep with a small synthetic sequence: exactly one
TrackedPoints per image with its stamp, empty before the query, the query's estimate on every
image after it, fresh exactly on the refinement frames of the published schedule
(k + 1) % 8 == 0 once 16 frames are held: frame 15 (the default early_first_window: false).
"""

import os
import subprocess
import tempfile
import threading
import unittest

import roslib.packages
import rospy
import rostest
import torch
from pruning_msgs.msg import TrackedPoints, TrackerQuery
from pruning_msgs.srv import AddTrackerQuery
from sensor_msgs.msg import Image

from point_tracking.cotracker3_model import CoTrackerThreeOnline
from point_tracking.synthetic import MovingPlaneSequence

NODE = "cotracker3_tracker_under_test"


class CoTracker3NodeTest(unittest.TestCase):
    """tracker_node + cotracker3 in lockstep."""

    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        checkpoint = os.path.join(self.tmp.name, "scaled_online.pth")
        torch.manual_seed(0)
        torch.save(CoTrackerThreeOnline().state_dict(), checkpoint)
        params = {"backend": "cotracker3", "cotracker3/checkpoint": checkpoint,
                  "cotracker3/device": "cpu", "cotracker3/model_resolution": [64, 96],
                  "cotracker3/iters": 1}
        for key, value in params.items():
            rospy.set_param("/%s/%s" % (NODE, key), value)
        node = roslib.packages.find_node("cotracker_ros", "tracker_node")
        self.assertTrue(node, "tracker_node executable not found")
        self.proc = subprocess.Popen([node[0], "__name:=" + NODE])
        self.cond = threading.Condition()
        self.points = []
        rospy.Subscriber("/tracker/points", TrackedPoints, self._on_points, queue_size=100)
        self.image_pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=5)
        try:
            rospy.wait_for_service("/tracker/add_query", timeout=60.0)
        except rospy.ROSException:
            self.fail("/tracker/add_query did not appear within 60 s (exit status %s)"
                      % self.proc.poll())
        self.add_query = rospy.ServiceProxy("/tracker/add_query", AddTrackerQuery)
        while self.image_pub.get_num_connections() == 0:
            rospy.sleep(0.05)

    def tearDown(self):
        self.proc.terminate()
        self.proc.wait(timeout=20)
        self.tmp.cleanup()

    def _on_points(self, msg):
        with self.cond:
            self.points.append(msg)
            self.cond.notify_all()

    def test_cotracker3_backend_in_lockstep(self):
        seq = MovingPlaneSequence(width=128, height=96, num_frames=17, occluder=False,
                                  motion_amplitude=(6.0, 4.0))
        stamps = []
        for k in range(17):
            img = seq.frame(k)
            msg = Image(height=96, width=128, encoding="rgb8", step=3 * 128)
            msg.header.stamp = rospy.Time.from_sec(50.0 + k / 30.0)
            msg.data = img.tobytes()
            stamps.append(msg.header.stamp)
            count = len(self.points)
            self.image_pub.publish(msg)
            with self.cond:
                ok = self.cond.wait_for(lambda: len(self.points) > count, timeout=60.0)
            self.assertTrue(ok, "no /tracker/points for frame %d" % k)
            out = self.points[-1]
            self.assertEqual(out.header.stamp, msg.header.stamp)
            if k == 0:
                self.assertEqual(out.points, [])
                q = TrackerQuery(action=TrackerQuery.ADD, id=4, u=60.5, v=40.5)
                q.header.stamp = msg.header.stamp
                res = self.add_query(q)
                self.assertTrue(res.accepted, res.message)
                continue
            self.assertEqual([p.id for p in out.points], [4], "frame %d" % k)
            p = out.points[0]
            self.assertEqual(p.fresh, k == 15, "frame %d" % k)
            self.assertTrue(0.0 <= p.confidence <= 1.0)
            self.assertTrue(0.0 <= p.u <= 128.0 and 0.0 <= p.v <= 96.0)
        self.assertEqual([m.header.stamp for m in self.points], stamps,
                         "not exactly one message per image, in order")


if __name__ == "__main__":
    rospy.init_node("check_tracker_node_cotracker3")
    rostest.rosrun("cotracker_ros", "tracker_node_cotracker3", CoTracker3NodeTest)
