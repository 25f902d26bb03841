#!/usr/bin/env python3
"""rostest checker: drives tracker_node with a synthetic sequence in lockstep and checks it.

Publishes frame k of point_tracking.synthetic.MovingPlaneSequence on /camera/color/image_raw
(stamp k/30 s), waits for the /tracker/points message stamped with it, and checks: exactly one
message per image, empty before the first query, the query service and topic (bad queries
rejected), the tracked pixel against the exact ground truth, and /tracker/debug_image; and
that a bad parameter makes the node exit non-zero with a message naming the key.
"""

import math
import subprocess
import threading
import time
import unittest

import roslib.packages
import rospy
import rostest
from pruning_msgs.msg import TrackedPoints, TrackerQuery
from pruning_msgs.srv import AddTrackerQuery
from sensor_msgs.msg import Image

from point_tracking.synthetic import MovingPlaneSequence

NUM_FRAMES = 40
DT = 1.0 / 30.0


class TrackerNodeTest(unittest.TestCase):
    """One lockstep run of tracker_node on the synthetic sequence."""

    def setUp(self):
        self.seq = MovingPlaneSequence(num_frames=NUM_FRAMES, seed=5, occluder=False)
        self.cond = threading.Condition()
        self.points = []
        self.debug = []
        rospy.Subscriber("/tracker/points", TrackedPoints, self._on_points, queue_size=100)
        rospy.Subscriber("/tracker/debug_image", Image, self._on_debug, queue_size=100)
        self.image_pub = rospy.Publisher("/camera/color/image_raw", Image, queue_size=5)
        self.query_pub = rospy.Publisher("/tracker/query", TrackerQuery, queue_size=5)
        try:
            rospy.wait_for_service("/tracker/add_query", timeout=30.0)
        except rospy.ROSException:
            self.fail("/tracker/add_query did not appear within 30 s: is tracker_node running?")
        self.add_query = rospy.ServiceProxy("/tracker/add_query", AddTrackerQuery)
        deadline = rospy.Time.now() + rospy.Duration(10.0)
        while self.image_pub.get_num_connections() == 0 and rospy.Time.now() < deadline:
            rospy.sleep(0.05)

    def _on_points(self, msg):
        with self.cond:
            self.points.append(msg)
            self.cond.notify_all()

    def _on_debug(self, msg):
        self.debug.append(msg)

    def publish(self, k):
        img = self.seq.frame(k)
        msg = Image(height=img.shape[0], width=img.shape[1], encoding="rgb8", step=3 * 640)
        msg.header.stamp = rospy.Time.from_sec(100.0 + k * DT)
        msg.header.frame_id = "camera_color_optical_frame"
        msg.data = img.tobytes()
        count = len(self.points)
        sent = time.perf_counter()
        self.image_pub.publish(msg)
        with self.cond:
            ok = self.cond.wait_for(lambda: len(self.points) > count, timeout=10.0)
        round_trip = time.perf_counter() - sent
        self.assertTrue(ok, "no /tracker/points for frame %d within 10 s" % k)
        out = self.points[-1]
        # The tracker's own time on the image is part of the round trip, never more.
        self.assertGreater(out.processing_time_s, 0.0)
        self.assertLess(out.processing_time_s, round_trip)
        self.assertEqual(out.header.stamp, msg.header.stamp, "points stamped with another image")
        self.assertEqual(out.header.frame_id, "camera_color_optical_frame")
        self.assertEqual(out.frames_skipped, 0, "lockstep mode skipped an image")
        return out, msg.header.stamp

    def query(self, qid, u, v, stamp, action=TrackerQuery.ADD):
        q = TrackerQuery(action=action, id=qid, u=u, v=v)
        q.header.stamp = stamp
        return self.add_query(q)

    def test_tracks_the_synthetic_sequence(self):
        first, stamp0 = self.publish(0)
        self.assertEqual(first.points, [], "points without a query")
        second, _ = self.publish(1)
        x0, y0 = 300.0, 220.0  # picked on frame 0, sent after frame 1: applied on frame 0
        for bad in [(float("nan"), 10.0), (-1.0, 10.0), (640.0, 10.0), (10.0, 480.5)]:
            res = self.query(9, bad[0], bad[1], stamp0)
            self.assertFalse(res.accepted, "accepted a bad query %s" % (bad,))
            self.assertIn("rejected", res.message)
        res = self.query(9, 0.0, 0.0, stamp0, action=TrackerQuery.REMOVE)
        self.assertFalse(res.accepted)
        self.assertIn("no live query", res.message)
        res = self.query(1, x0, y0, stamp0)
        self.assertTrue(res.accepted, res.message)
        self.assertIn("on its image", res.message)
        self.assertFalse(self.query(1, 5.0, 5.0, stamp0).accepted, "duplicate id accepted")
        truth = self.seq.track(x0, y0, 0)
        errors = []
        for k in range(2, NUM_FRAMES):
            if k == 20:  # a second query through the topic, then removed through the topic
                q = TrackerQuery(action=TrackerQuery.ADD, id=2, u=100.0, v=100.0)
                self.query_pub.publish(q)
            if k == 30:
                self.query_pub.publish(TrackerQuery(action=TrackerQuery.REMOVE, id=2))
            out, _ = self.publish(k)
            ids = [p.id for p in out.points]
            if k < 20 or k > 33:  # the topic queries arrive asynchronously
                self.assertEqual(ids, [1], "frame %d" % k)
            p = out.points[ids.index(1)]
            x, y, _ = truth[k]
            errors.append(math.hypot(p.u - x, p.v - y))
            self.assertTrue(p.visible and p.fresh, "frame %d: lost on a clear sequence" % k)
        self.assertLess(sum(errors) / len(errors), 0.5, "mean error %s" % errors)
        self.assertLess(max(errors), 1.5)
        self.assertIn([1, 2], [[p.id for p in m.points] for m in self.points[21:30]],
                      "the topic query did not take effect")
        self.assertEqual(len(self.points), NUM_FRAMES, "not exactly one message per image")
        rospy.sleep(0.3)
        self.assertGreater(len(self.debug), NUM_FRAMES // 2, "too few debug images")
        d = self.debug[-1]
        self.assertEqual((d.width, d.height, d.encoding), (640, 480, "rgb8"))

    def test_bad_parameters_make_the_node_exit_non_zero_naming_the_key(self):
        cases = [({"klt/win_size": 20}, "~klt/win_size"),
                 ({"backend": "cotracker3", "cotracker3/checkpoint": "/nonexistent.pth"},
                  "~cotracker3/checkpoint")]
        for i, (params, key) in enumerate(cases):
            name = "bad_tracker_%d" % i
            for param, value in params.items():
                rospy.set_param("/%s/%s" % (name, param), value)
            node = roslib.packages.find_node("cotracker_ros", "tracker_node")
            self.assertTrue(node, "tracker_node executable not found")
            proc = subprocess.run([node[0], "__name:=" + name],
                                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                  timeout=60, universal_newlines=True)
            self.assertNotEqual(proc.returncode, 0, proc.stdout)
            self.assertIn(key, proc.stdout)


if __name__ == "__main__":
    rospy.init_node("check_tracker_node")
    rostest.rosrun("cotracker_ros", "tracker_node_klt", TrackerNodeTest)
