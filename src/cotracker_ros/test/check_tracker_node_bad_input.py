#!/usr/bin/env python3
"""rostest checker: tracker_node on bad input (docs/bad_input.md), one probe per case.

Each case starts its own tracker_node (klt, config/tracker.yaml loaded under /tracker_yaml by
tracker_node_bad_input.test, plus the case's parameters) with its topics remapped under its
name, so that a case begins on a fresh node. Every case asserts one answer per image (stamped
like it), the refusal text (in the service answer or the node's log), that the node is still
alive, and that a good image after the bad one is answered with a correct point.
"""

import math
import subprocess
import tempfile
import threading
import unittest

import cv2
import numpy as np
import roslib.packages
import rospy
import rostest
from pruning_msgs.msg import TrackedPoints, TrackerQuery
from pruning_msgs.srv import AddTrackerQuery
from sensor_msgs.msg import Image

from point_tracking.config import make_tracker, parse_config
from point_tracking.synthetic import MovingPlaneSequence

DT = 1.0 / 30.0
X0, Y0 = 300.0, 220.0  # the query's pixel on the frame it is picked on
TOPICS = {"/camera/color/image_raw": "image", "/tracker/points": "points",
          "/tracker/query": "query", "/tracker/add_query": "add_query",
          "/tracker/debug_image": "debug_image"}


def image_msg(rgb, encoding="rgb8", stamp=None, step_padding=0):
    """rgb (HxWx3 uint8) in the given encoding (converted with OpenCV, as a driver would)."""
    if encoding == "bgr8":
        pixels = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    elif encoding == "rgba8":
        pixels = cv2.cvtColor(rgb, cv2.COLOR_RGB2RGBA)
    elif encoding == "bgra8":
        pixels = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGRA)
    elif encoding == "mono8":
        pixels = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    elif encoding == "32FC1":
        pixels = rgb[:, :, 0].astype(np.float32)
    else:
        pixels = rgb
    height, width = rgb.shape[:2]
    row_bytes = width * pixels.itemsize * (pixels.shape[2] if pixels.ndim == 3 else 1)
    rows = np.ascontiguousarray(pixels).view(np.uint8).reshape(height, row_bytes)
    if step_padding:
        rows = np.hstack([rows, np.full((height, step_padding), 77, np.uint8)])
    msg = Image(height=height, width=width, encoding=encoding, step=rows.shape[1])
    msg.data = np.ascontiguousarray(rows).tobytes()
    msg.header.frame_id = "camera_color_optical_frame"
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


class Probe:
    """One tracker_node under /NAME with its topics, its answers and its log."""

    def __init__(self, test, name, params):
        self.name = name
        base = dict(rospy.get_param("/tracker_yaml"))
        base.update(backend="klt", **params)
        rospy.set_param("/" + name, base)
        self.cfg = parse_config(base)
        self.cond = threading.Condition()
        self.points = []
        self.log = tempfile.NamedTemporaryFile("w+", prefix=name, suffix=".log")
        node = roslib.packages.find_node("cotracker_ros", "tracker_node")
        test.assertTrue(node, "tracker_node executable not found")
        remaps = ["%s:=/%s/%s" % (topic, name, short) for topic, short in TOPICS.items()]
        self.proc = subprocess.Popen([node[0], "__name:=" + name] + remaps,
                                     stdout=self.log, stderr=subprocess.STDOUT)
        self.sub = rospy.Subscriber("/%s/points" % name, TrackedPoints, self._on_points,
                                    queue_size=1000)
        self.image_pub = rospy.Publisher("/%s/image" % name, Image, queue_size=100)
        self.query_pub = rospy.Publisher("/%s/query" % name, TrackerQuery, queue_size=100)
        try:
            rospy.wait_for_service("/%s/add_query" % name, timeout=60.0)
        except rospy.ROSException:
            test.fail("%s: /add_query did not appear within 60 s:\n%s" % (name, self.output()))
        self.add_query = rospy.ServiceProxy("/%s/add_query" % name, AddTrackerQuery)
        for connected in (self.image_pub, self.query_pub, self.sub):
            deadline = rospy.Time.now() + rospy.Duration(30.0)
            while connected.get_num_connections() == 0 and rospy.Time.now() < deadline:
                rospy.sleep(0.05)

    def _on_points(self, msg):
        with self.cond:
            self.points.append(msg)
            self.cond.notify_all()

    def output(self):
        self.log.flush()
        with open(self.log.name) as f:
            return f.read()

    def wait_log(self, text, timeout=10.0):
        deadline = rospy.Time.now() + rospy.Duration(timeout)
        while text not in self.output() and rospy.Time.now() < deadline:
            rospy.sleep(0.05)
        return text in self.output()

    def wait_answer(self, stamp, timeout=20.0):
        """The one TrackedPoints stamped like this image (None when it did not come)."""
        with self.cond:
            self.cond.wait_for(lambda: any(m.header.stamp == stamp for m in self.points),
                               timeout=timeout)
            answers = [m for m in self.points if m.header.stamp == stamp]
        return answers[0] if len(answers) == 1 else None

    def send(self, test, msg):
        """Publishes an image and returns its one answer (asserting exactly one, in order)."""
        count = len(self.points)
        self.image_pub.publish(msg)
        out = self.wait_answer(msg.header.stamp)
        test.assertIsNotNone(out, "%s: no answer to the %dx%d %s image stamped %.3f\n%s" % (
            self.name, msg.width, msg.height, msg.encoding, msg.header.stamp.to_sec(),
            self.output()[-3000:]))
        test.assertEqual(len(self.points), count + 1, "not one answer per image")
        test.assertEqual(out.header.frame_id, msg.header.frame_id)
        return out

    def query(self, qid, u, v, stamp, action=TrackerQuery.ADD):
        q = TrackerQuery(action=action, id=qid, u=u, v=v)
        q.header.stamp = stamp
        return self.add_query(q)

    def close(self, test):
        alive = self.proc.poll() is None
        self.proc.terminate()
        try:
            self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()
        self.sub.unregister()
        self.image_pub.unregister()
        self.query_pub.unregister()
        test.assertTrue(alive, "%s died:\n%s" % (self.name, self.output()[-3000:]))


class TrackerNodeBadInputTest(unittest.TestCase):
    """One fresh tracker_node per case."""

    def setUp(self):
        self.seq = MovingPlaneSequence(num_frames=40, seed=5, occluder=False)
        self.probe = None

    def tearDown(self):
        if self.probe is not None:
            self.probe.close(self)

    def start(self, params=None):
        name = "probe_" + self.id().rsplit(".", 1)[-1][5:]
        self.probe = Probe(self, name[:60], params or {})
        return self.probe

    def stamp(self, k):
        return rospy.Time.from_sec(100.0 + k * DT)

    def frame(self, k, **kwargs):
        return image_msg(self.seq.frame(k), stamp=self.stamp(k), **kwargs)

    def assert_tracked(self, out, k, k0, x0=X0, y0=Y0, qid=1):
        """The point picked at (x0, y0) on frame k0 is within 1.5 px of the truth in frame k."""
        self.assertEqual([p.id for p in out.points], [qid], "frame %d" % k)
        p = out.points[0]
        x, y, _ = self.seq.track(x0, y0, k0)[k]
        self.assertTrue(p.visible and p.fresh, "frame %d: %s" % (k, p))
        self.assertLess(math.hypot(p.u - x, p.v - y), 1.5, "frame %d: %s vs (%.2f, %.2f)"
                        % (k, p, x, y))

    def start_tracking(self, probe, k0=0):
        """Frames k0 and k0 + 1, then query 1 on frame k0; returns the next frame index."""
        probe.send(self, self.frame(k0))
        probe.send(self, self.frame(k0 + 1))
        res = probe.query(1, X0, Y0, self.stamp(k0))
        self.assertTrue(res.accepted, res.message)
        self.assertIn("on its image", res.message)
        return k0 + 2

    # -- cases -------------------------------------------------------------------------------------
    def test_good_input_gets_the_bare_backend_s_exact_numbers(self):
        """Lockstep on good 640x480 rgb8 images: the node's answers are those of the backend
        run here on the same frames (the campaign's figures do not depend on the node)."""
        probe = self.start()
        bare = make_tracker(probe.cfg)
        for k in range(25):
            out = probe.send(self, self.frame(k))
            expected = bare.update(self.seq.frame(k), self.stamp(k).to_nsec())
            if k == 1:
                self.assertTrue(probe.query(1, X0, Y0, self.stamp(0)).accepted)
                bare.add_query(1, X0, Y0, self.stamp(0).to_nsec())
            self.assertEqual([(p.id, p.u, p.v, p.visible, p.fresh) for p in out.points],
                             [(p.id, p.u, p.v, p.visible, p.fresh) for p in expected])
            self.assertEqual([p.confidence for p in out.points],
                             [np.float32(p.confidence) for p in expected])
            self.assertEqual(out.frames_skipped, 0)
        self.assert_tracked(out, 24, 0)

    def test_a_size_change_is_answered_and_resets_the_tracker(self):
        probe = self.start()
        k = self.start_tracking(probe)
        small = image_msg(np.ascontiguousarray(self.seq.frame(k)[::2, ::2]), stamp=self.stamp(k))
        out = probe.send(self, small)
        self.assertEqual(out.points, [], "query 1 kept across a size change")
        self.assertTrue(probe.wait_log("image size changed from 640x480 to 320x240: tracker "
                                       "reset, queries 1 dropped"), probe.output())
        # Back to 640x480: answered (another reset), and a new query tracks correctly.
        k0 = k + 1
        k = self.start_tracking(probe, k0)
        for k in range(k, k + 6):
            self.assert_tracked(probe.send(self, self.frame(k)), k, k0)

    def test_a_too_small_image_is_answered_and_changes_nothing(self):
        probe = self.start()
        k = self.start_tracking(probe)
        last = probe.send(self, self.frame(k))
        for k, (w, h) in enumerate([(1, 1), (0, 0)], k + 1):
            bad = image_msg(np.zeros((h, w, 3), np.uint8), stamp=self.stamp(k))
            out = probe.send(self, bad)
            self.assertEqual([(p.id, p.u, p.v, p.fresh) for p in out.points],
                             [(1, last.points[0].u, last.points[0].v, False)],
                             "not the last estimate flagged fresh: false")
        self.assertTrue(probe.wait_log("image 1x1 is too small (the tracker needs at least "
                                       "32x32 px)"), probe.output())
        for k in range(k + 1, k + 5):
            self.assert_tracked(probe.send(self, self.frame(k)), k, 0)

    def test_a_1x1_first_image_does_not_brick_the_node(self):
        probe = self.start()
        first = probe.send(self, image_msg(np.zeros((1, 1, 3), np.uint8), stamp=self.stamp(0)))
        self.assertEqual(first.points, [])
        res = probe.query(1, 0.0, 0.0, self.stamp(0))
        self.assertFalse(res.accepted)
        self.assertEqual(res.message, "query 1 rejected: no image received yet")
        k = self.start_tracking(probe, 1)
        for k in range(k, k + 6):
            self.assert_tracked(probe.send(self, self.frame(k)), k, 1)

    def test_queries_beyond_max_queries_are_refused(self):
        probe = self.start()
        cap = probe.cfg.max_queries
        self.assertEqual(cap, 16, "the shipped default")
        k = self.start_tracking(probe)
        for qid in range(2, cap + 1):
            res = probe.query(qid, 40.0 + 35.0 * qid, 400.0, self.stamp(0))
            self.assertTrue(res.accepted, res.message)
        res = probe.query(99, 320.0, 100.0, self.stamp(0))
        self.assertFalse(res.accepted)
        self.assertEqual(res.message, "query 99 rejected: 16 queries are live, the most this "
                         "tracker takes (max_queries in tracker.yaml); remove one first")
        probe.query_pub.publish(TrackerQuery(action=TrackerQuery.ADD, id=98, u=320.0, v=100.0))
        self.assertTrue(probe.wait_log("query 98 rejected: 16 queries are live"), probe.output())
        out = probe.send(self, self.frame(k))
        self.assertEqual(sorted(p.id for p in out.points), list(range(1, cap + 1)))
        self.assertTrue(probe.query(5, 0.0, 0.0, self.stamp(0), TrackerQuery.REMOVE).accepted)
        for qid in range(2, cap + 1):
            if qid != 5:
                probe.query(qid, 0.0, 0.0, self.stamp(0), TrackerQuery.REMOVE)
        for k in range(k + 1, k + 4):
            self.assert_tracked(probe.send(self, self.frame(k)), k, 0)

    def test_a_query_at_1e300_gets_a_short_refusal(self):
        probe = self.start()
        k = self.start_tracking(probe)
        res = probe.query(2, 1e300, 10.0, self.stamp(0))
        self.assertFalse(res.accepted)
        self.assertEqual(res.message,
                         "query 2 rejected: (1e+300, 10.00) lies outside the 640x480 image")
        for k in range(k, k + 3):
            self.assert_tracked(probe.send(self, self.frame(k)), k, 0)

    def test_every_encoding_cv_bridge_converts_is_tracked_and_others_refused(self):
        probe = self.start()
        k = self.start_tracking(probe)
        # The same frames in every accepted colour encoding, and a padded step: the same
        # tracker input, so the same points as a bare backend on the rgb8 frames.
        bare = make_tracker(probe.cfg)
        bare.update(self.seq.frame(0), 0)
        bare.update(self.seq.frame(1), 1)
        bare.add_query(1, X0, Y0, 0)
        for k, (encoding, padding) in enumerate(
                [("bgr8", 0), ("rgba8", 0), ("bgra8", 0), ("mono8", 0), ("rgb8", 64),
                 ("bgr8", 6)], k):
            out = probe.send(self, self.frame(k, encoding=encoding, step_padding=padding))
            expected = bare.update(self.seq.frame(k), k)
            if encoding != "mono8":  # mono8 drops the colour the klt's grey image is made of
                self.assertEqual([(p.u, p.v) for p in out.points],
                                 [(p.u, p.v) for p in expected], encoding)
            self.assert_tracked(out, k, 0)
        k += 1
        out = probe.send(self, self.frame(k, encoding="32FC1"))
        self.assertEqual([p.fresh for p in out.points], [False])
        self.assertTrue(probe.wait_log(
            "unsupported image encoding '32FC1' (accepted: rgb8, bgr8, rgba8, bgra8, mono8"),
            probe.output())
        self.assertNotIn("expected rgb8", probe.output())
        for k in range(k + 1, k + 3):
            self.assert_tracked(probe.send(self, self.frame(k)), k, 0)

    def test_live_mode_skips_stale_images_and_says_how_many(self):
        # A budget far above this machine's delays, so that only the images made old are.
        probe = self.start({"live": True, "live_max_frame_age_s": 2.0})

        def live(k, age=0.0):
            msg = image_msg(self.seq.frame(k), stamp=rospy.Time.now() - rospy.Duration(age))
            probe.image_pub.publish(msg)
            return msg.header.stamp

        first = probe.wait_answer(live(0))
        self.assertIsNotNone(first, probe.output()[-3000:])
        self.assertEqual(first.frames_skipped, 0)
        # Images 10 s old are skipped (no answer); the next image's answer counts them.
        for k in range(1, 4):
            live(k, age=10.0)
        out = probe.wait_answer(live(4))
        self.assertIsNotNone(out, probe.output()[-3000:])
        self.assertEqual(len(probe.points), 2, "a stale image was answered")
        self.assertEqual(out.frames_skipped, 3)
        # A burst: the queue of 1 keeps the newest image; every image is either answered or
        # counted in a later answer's frames_skipped.
        stamps = [live(k) for k in range(5, 25)]
        self.assertIsNotNone(probe.wait_answer(stamps[-1]),
                             "the newest image of a burst was not answered")
        burst = probe.points[2:]
        rospy.loginfo("live burst of %d images: %d answered, frames_skipped %s", len(stamps),
                      len(burst), [m.frames_skipped for m in burst])
        self.assertEqual(len(burst) + sum(m.frames_skipped for m in burst), len(stamps),
                         "answers %d, skipped %s" % (len(burst),
                                                     [m.frames_skipped for m in burst]))
        # Tracking on live images: a query on the newest image, followed on the next ones.
        res = probe.query(1, X0, Y0, stamps[-1])
        self.assertTrue(res.accepted, res.message)
        self.assertIn("on its image", res.message)
        for k in range(25, 29):
            out = probe.wait_answer(live(k))
            self.assertIsNotNone(out)
            self.assertEqual(out.frames_skipped, 0)
            self.assert_tracked(out, k, 24)


if __name__ == "__main__":
    rospy.init_node("check_tracker_node_bad_input")
    rostest.rosrun("cotracker_ros", "tracker_node_bad_input", TrackerNodeBadInputTest)
