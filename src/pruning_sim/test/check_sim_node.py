#!/usr/bin/env python3
"""rostest checker of pruning_sim_node: every topic, consistent stamps, lockstep, services, and
the real controller's rule that a command stamped with an (old) image's stamp is dropped.

Every check waits for an event (a frame with a given stamp, a counter of /sim/status); the
deadlines of the waits only bound a hang and are never what is checked."""
import collections
import subprocess
import threading
import time
import unittest

import numpy as np
import roslib.packages
import rospy
import rostest
from cv_bridge import CvBridge
from pruning_description.urdf_builder import ARM_JOINTS
from pruning_msgs.msg import Contacts, GroundTruth, PruningPoints, ServoState, SimStatus
from pruning_msgs.srv import CutBranch, ListPruningPoints, ResetSim
from rosgraph_msgs.msg import Clock
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

DT = 1.0 / 30.0
# Deadlines of the waits: they only bound a hang. Above lockstep_timeout (3 s in
# sim_node.test), so that an unanswered frame is released before the wait gives up.
HANG = 20.0
TOPICS = {
    '/camera/color/image_raw': Image,
    '/camera/color/camera_info': CameraInfo,
    '/camera/aligned_depth_to_color/image_raw': Image,
    '/camera/aligned_depth_to_color/camera_info': CameraInfo,
    '/joint_states': JointState,
    '/sim/contacts': Contacts,
    '/sim/status': SimStatus,
    '/sim/ground_truth': GroundTruth,  # stamped with the frame's capture time, like the images
}


class SimNodeCheck(unittest.TestCase):
    """Drives the simulator as the servo would and checks what it publishes."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_sim_node')
        cls.lock = threading.Lock()
        cls.by_topic = collections.defaultdict(dict)  # topic -> {stamp_ns: msg}
        cls.color_arrivals = []                       # stamp_ns, in arrival order
        cls.clock = []
        cls.points = []
        cls.per_frame = [rospy.Subscriber(topic, cls_type, cls.on_msg, callback_args=topic,
                                          queue_size=50)
                         for topic, cls_type in TOPICS.items()]
        cls.per_frame.append(rospy.Subscriber(
            '/clock', Clock, lambda m: cls.clock.append(m.clock.to_nsec()), queue_size=100))
        rospy.Subscriber('/sim/pruning_points', PruningPoints, lambda m: cls.points.append(m),
                         queue_size=5)
        cls.command_pub = rospy.Publisher('/scaled_pos_joint_traj_controller/command',
                                          JointTrajectory, queue_size=10)
        cls.state_pub = rospy.Publisher('/servo/state', ServoState, queue_size=10)

    @classmethod
    def on_msg(cls, msg, topic):
        with cls.lock:
            stamp = msg.header.stamp.to_nsec()
            cls.by_topic[topic][stamp] = msg
            if topic == '/camera/color/image_raw':
                cls.color_arrivals.append(stamp)

    def wait_for(self, predicate, timeout=HANG):
        """Waits until predicate() (called locked) holds; False when timeout [s] (a hang guard)
        ran out first."""
        end = time.time() + timeout
        while time.time() < end:
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.005)
        return False

    def at(self, topic, stamp_ns, tolerance_ns=100000):
        """The message of topic stamped within tolerance of stamp_ns, or None (call locked)."""
        for stamp, msg in self.by_topic[topic].items():
            if abs(stamp - stamp_ns) <= tolerance_ns:
                return msg
        return None

    def answer(self, image_stamp_ns, positions, command_stamp=rospy.Time(0)):
        """Answers a frame as the servo does: a command (stamped 'now' by default), then the
        state naming the image it answered."""
        msg = JointTrajectory()
        msg.header.stamp = command_stamp
        msg.joint_names = list(reversed(ARM_JOINTS))  # by name, not by order
        msg.points = [JointTrajectoryPoint(positions=list(reversed(positions)),
                                           time_from_start=rospy.Duration(DT))]
        self.command_pub.publish(msg)
        state = ServoState()
        state.header.stamp = rospy.Time(int(image_stamp_ns // 1000000000),
                                        int(image_stamp_ns % 1000000000))
        state.command_sent = True
        self.state_pub.publish(state)

    def missed(self, stamp_ns):
        """The simulator's missed_commands in the /sim/status of the frame stamped stamp_ns
        (frames it advanced past without an answer before this one), waiting for it."""
        self.assertTrue(self.wait_for(lambda: stamp_ns in self.by_topic['/sim/status']),
                        'no /sim/status stamped %d' % stamp_ns)
        with self.lock:
            return self.by_topic['/sim/status'][stamp_ns].missed_commands

    def after_reset(self):
        """The colour frames since the reset to 100 s (call locked)."""
        return [stamp for stamp in self.color_arrivals if stamp >= 100e9]

    def test_node(self):
        self.assertTrue(self.wait_for(lambda: self.points), 'no latched /sim/pruning_points')
        self.assertGreater(len(self.points[-1].points), 20)
        # Wait for the command publisher to be connected, then for a first frame.
        self.assertTrue(self.wait_for(lambda: self.command_pub.get_num_connections() > 0 and
                                      self.state_pub.get_num_connections() > 0))
        # Each topic connects on its own: a frame published before all of them were connected
        # lacks messages here. The second frame after that was published after it.
        self.assertTrue(self.wait_for(lambda: all(
            subscriber.get_num_connections() > 0 for subscriber in self.per_frame)))
        with self.lock:
            count = len(self.color_arrivals)
        self.assertTrue(self.wait_for(lambda: len(self.color_arrivals) > count + 1),
                        'no colour image')
        first = self.color_arrivals[count + 1]
        # Frames are published camera_latency after their capture; the joint states then.
        latency = rospy.get_param('/pruning_sim/camera_latency')
        latency_ns = int(round(latency * 1e9))
        self.assertTrue(self.wait_for(lambda: first in self.by_topic['/sim/status']))
        with self.lock:
            self.assertAlmostEqual(self.by_topic['/sim/status'][first].camera_latency, latency)
        # Before any command the arm stands at the configured start pose.
        start = rospy.get_param('/pruning_sim/start_joint_positions')
        self.assertTrue(self.wait_for(lambda: self.at('/joint_states', first + latency_ns)))
        with self.lock:
            js = self.at('/joint_states', first + latency_ns)
        for name, value in start.items():
            self.assertAlmostEqual(js.position[js.name.index(name)], value, places=6)
        # Lockstep: unanswered, the simulator waits (lockstep_timeout), then advances to the
        # next frame, one period on, and counts the unanswered frame as missed.
        with self.lock:
            stamp_a = self.color_arrivals[-1]
            count = len(self.color_arrivals)
        self.assertTrue(self.wait_for(lambda: len(self.color_arrivals) > count),
                        'the bounded lockstep wait never released')
        with self.lock:
            current = self.color_arrivals[-1]
            self.assertEqual(len(self.color_arrivals), count + 1)
        self.assertAlmostEqual((current - stamp_a) * 1e-9, DT, delta=1e-6)
        self.assertEqual(self.missed(current), self.missed(stamp_a) + 1,
                         'the unanswered frame was not counted as missed')
        self.assertTrue(self.wait_for(lambda: self.at('/joint_states', current + latency_ns)))
        with self.lock:
            self.assertGreaterEqual(self.by_topic['/sim/status'][current].missed_commands, 1)
            js = self.at('/joint_states', current + latency_ns)
            q0 = [js.position[js.name.index(j)] for j in ARM_JOINTS]
        target = list(q0)
        target[0] += 0.05
        # Answer 30 frames at once as they come; each answer must release the next frame, one
        # period on, with no miss counted (it was the answer, not the bounded wait, that did).
        stamps = [current]
        for _ in range(30):
            self.answer(stamps[-1], target)
            ok = self.wait_for(lambda: self.color_arrivals[-1] > stamps[-1])
            self.assertTrue(ok, 'an answered frame did not advance the simulator')
            with self.lock:
                new = self.color_arrivals[-1]
            self.assertAlmostEqual((new - stamps[-1]) * 1e-9, DT, delta=1e-6)
            self.assertEqual(self.missed(new), self.missed(stamps[-1]),
                             'an answered frame was released by the bounded wait')
            stamps.append(new)

        def published(topic, stamp):
            return stamp + (latency_ns if topic in ('/joint_states', '/sim/contacts') else 0)

        def missing():  # (topic, stamp) of the frames seen (colour image) not (yet) received
            return [(topic, published(topic, stamp)) for stamp in stamps for topic in TOPICS
                    if self.at(topic, published(topic, stamp)) is None]
        # The topics of a frame come on connections of their own: wait for all of them.
        self.wait_for(lambda: not missing() and
                      self.at('/joint_states', stamps[-1] + latency_ns) and
                      self.clock and max(self.clock) >= stamps[-1] + latency_ns - 100000)
        with self.lock:
            self.assertEqual(missing(), [], 'topics lack the stamps of answered frames')
            self.assertGreaterEqual(max(self.clock), stamps[-1] + latency_ns - 100000)
            color = self.by_topic['/camera/color/image_raw'][stamps[-1]]
            depth = self.by_topic['/camera/aligned_depth_to_color/image_raw'][stamps[-1]]
            info = self.by_topic['/camera/color/camera_info'][stamps[-1]]
            js = self.at('/joint_states', stamps[-1] + latency_ns)
            status = self.by_topic['/sim/status'][stamps[-1]]
            truths = [self.by_topic['/sim/ground_truth'][stamp] for stamp in stamps]
        # Ground truth: one per frame, pruner_tcp 0.20 m ahead of the camera, the arm moving
        # while it follows the command (and the frame numbers those of the status).
        self.assertEqual([t.frame for t in truths],
                         [self.by_topic['/sim/status'][stamp].frame for stamp in stamps])
        for truth in truths:
            c, t, q = (truth.camera_pose.position, truth.tcp_pose.position,
                       truth.camera_pose.orientation)
            forward = Rotation.from_quat([q.x, q.y, q.z, q.w]).apply([0.0, 0.0, 1.0])
            for axis in range(3):
                self.assertAlmostEqual((t.x, t.y, t.z)[axis],
                                       (c.x, c.y, c.z)[axis] + 0.20 * forward[axis], places=6)
        self.assertGreater(max(t.max_joint_speed for t in truths), 0.01)
        self.assertEqual((color.width, color.height, color.encoding), (640, 480, 'rgb8'))
        self.assertEqual((depth.width, depth.height, depth.encoding), (640, 480, '16UC1'))
        self.assertEqual(color.header.frame_id, 'camera_color_optical_frame')
        self.assertAlmostEqual(info.K[0], 615.0)
        self.assertAlmostEqual(info.K[2], 320.0)
        self.assertGreater(np.count_nonzero(CvBridge().imgmsg_to_cv2(depth)), 1000)
        self.assertEqual(status.mode, 'lockstep')
        self.assertGreaterEqual(status.missed_commands, 1)  # the misses above, none since
        self.assertEqual(status.missed_commands,
                         self.by_topic['/sim/status'][current].missed_commands)
        pan = js.position[js.name.index('shoulder_pan_joint')]
        self.assertGreater(pan, q0[0] + 0.01, 'the arm did not follow the command')
        self.assertLessEqual(pan, target[0] + 1e-6)
        self.assertEqual(status.points_dropped, 0)
        self.assertGreaterEqual(status.trajectories_accepted, 30)

        # As a real controller: a command stamped with the image it answers starts in the past.
        # With camera latency >= one period its only point has passed on arrival: dropped.
        if latency >= DT:
            back = list(q0)
            for _ in range(5):
                self.answer(stamps[-1], back, command_stamp=rospy.Time(
                    int(stamps[-1] // 1000000000), int(stamps[-1] % 1000000000)))
                self.assertTrue(self.wait_for(lambda: self.color_arrivals[-1] > stamps[-1]))
                with self.lock:
                    stamps.append(self.color_arrivals[-1])
            self.assertTrue(self.wait_for(
                lambda: stamps[-1] in self.by_topic['/sim/status'] and
                self.at('/joint_states', stamps[-1] + latency_ns)))
            with self.lock:
                status = self.by_topic['/sim/status'][stamps[-1]]
                js = self.at('/joint_states', stamps[-1] + latency_ns)
            self.assertEqual(status.points_dropped, 5)
            self.assertEqual(status.trajectories_dropped, 5)
            self.assertAlmostEqual(js.position[js.name.index('shoulder_pan_joint')], pan,
                                   delta=0.002, msg='a dropped command moved the arm')

        rospy.wait_for_service('/sim/list_pruning_points', HANG)
        list_points = rospy.ServiceProxy('/sim/list_pruning_points', ListPruningPoints)
        listed = list_points(only_visible=True)
        self.assertGreaterEqual(len(listed.points), 2)
        for p in listed.points:
            self.assertTrue(p.visible and p.in_view)
            self.assertTrue(-0.5 <= p.u < 639.5 and -0.5 <= p.v < 479.5)
            self.assertGreater(p.depth, 0.2)
        n_before = len(self.points)
        old = self.points[-1].points[0].position
        # A reset that jumps the clock to 100 s and pauses after 2 frames of the new world.
        reset_sim = rospy.ServiceProxy('/sim/reset', ResetSim)
        reset = reset_sim(seed=5, start_time=100.0, pause_after_frames=2)
        self.assertTrue(reset.success, reset.message)
        self.assertTrue(self.wait_for(lambda: len(self.points) > n_before))
        self.assertNotEqual(self.points[-1].points[0].position, old)
        self.assertEqual(reset.first_frame, 3000)  # 100 s at 30 fps
        for k in range(2):  # answer the two frames as a servo outside a run does: state only
            self.assertTrue(self.wait_for(lambda: len(self.after_reset()) > k))
            with self.lock:
                stamp = self.after_reset()[k]
            state = ServoState()
            state.header.stamp = rospy.Time(int(stamp // 1000000000), int(stamp % 1000000000))
            self.state_pub.publish(state)
        # A service call is served from the simulator's callback queue, behind the answer to
        # the second frame: when it returns, the simulator has paused (unless it publishes on).
        list_points(only_visible=True)
        resumed = rospy.ServiceProxy('/sim/resume', Trigger)()
        with self.lock:
            after_reset = self.after_reset()
        self.assertTrue(resumed.success, resumed.message)
        self.assertEqual(resumed.message, 'resumed', 'the simulator did not pause after 2 frames')
        self.assertEqual(len(after_reset), 2, 'the simulator did not pause after 2 frames')
        self.assertAlmostEqual(after_reset[0] * 1e-9, 100.0, places=6)
        self.assertTrue(self.wait_for(lambda: len(self.after_reset()) > 2),
                        'no frame after /sim/resume')
        self.assertFalse(reset_sim(seed=5, start_time=50.0).success, 'the clock must not run back')
        bad = reset_sim(seed=5, joint_names=['no_such_joint'], joint_positions=[0.0])
        self.assertFalse(bad.success)
        # A start pose beyond a joint's limit is refused, naming it; the world stays.
        with self.lock:
            worlds = len(self.points)
        beyond = reset_sim(seed=6, joint_names=['elbow_joint'], joint_positions=[4.0])
        self.assertFalse(beyond.success)
        self.assertIn('elbow_joint at 4 rad is outside its limits', beyond.message)
        with self.lock:
            self.assertEqual(len(self.points), worlds, 'a refused reset changed the world')
        # A command beyond a limit is executed up to it and counted in /sim/status.
        with self.lock:
            stamp = self.color_arrivals[-1]
            js = self.at('/joint_states', stamp + latency_ns)
        self.assertIsNotNone(js)
        target = [js.position[js.name.index(name)] for name in ARM_JOINTS]
        target[ARM_JOINTS.index('elbow_joint')] = 4.0
        self.answer(stamp, target)
        self.assertTrue(self.wait_for(lambda: any(
            s > stamp and m.points_beyond_limits == 1
            for s, m in self.by_topic['/sim/status'].items())),
            'the point beyond the elbow limit was not counted in /sim/status')

        # A cut: the point and the part of its branch beyond it leave the world (the listing
        # and /sim/pruning_points); cutting it again is refused, naming it, and changes nothing.
        rospy.wait_for_service('/sim/cut_branch', HANG)
        cut_branch = rospy.ServiceProxy('/sim/cut_branch', CutBranch)
        target = list_points(only_visible=True).points[0]
        with self.lock:
            pruning_points_published = len(self.points)
        cut = cut_branch(pruning_point_id=target.id)
        self.assertTrue(cut.success, cut.message)
        self.assertEqual(cut.branch_id, target.branch_id)
        self.assertEqual(cut.removed_points[0], target.id)
        self.assertGreater(cut.removed_length, 0.1)
        self.assertTrue(self.wait_for(lambda: len(self.points) > pruning_points_published),
                        'no /sim/pruning_points after the cut')
        self.assertNotIn(target.id, [p.id for p in self.points[-1].points])
        self.assertNotIn(target.id, [p.id for p in list_points(only_visible=False).points])
        again = cut_branch(pruning_point_id=target.id)
        self.assertFalse(again.success)
        self.assertIn('no pruning point %d' % target.id, again.message)
        # A reset that keeps the world keeps the cut; one of another seed is refused; a plain
        # reset grows the tree anew.
        kept = reset_sim(seed=5, keep_world=True)
        self.assertTrue(kept.success, kept.message)
        self.assertIn('kept world seed 5', kept.message)
        self.assertNotIn(target.id, [p.id for p in list_points(only_visible=False).points])
        other = reset_sim(seed=6, keep_world=True)
        self.assertFalse(other.success)
        self.assertIn('keep_world keeps world seed 5, not seed 6', other.message)
        self.assertTrue(reset_sim(seed=5).success)
        self.assertIn(target.id, [p.id for p in list_points(only_visible=False).points])

    def test_bad_parameters_are_all_named_and_the_node_exits(self):
        # A second simulator under another name, with a misspelt key and a bad value: it must
        # refuse to start, naming both (and what is missing) with "/" keys, not run on.
        binaries = roslib.packages.find_node('pruning_sim', 'pruning_sim_node')
        self.assertTrue(binaries, 'pruning_sim_node not found: build the package')
        result = subprocess.run(
            [binaries[0], '__name:=bad_sim', '_orchard/num_tress:=5', '_camera_latency:=-1.0'],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60)
        output = result.stdout.decode(errors='replace')
        self.assertNotEqual(result.returncode, 0, output)
        self.assertIn('~orchard/num_tress (pruning_sim.yaml): unknown parameter', output)
        self.assertIn('~camera_latency (pruning_sim.yaml): must be in [0, 0.5] s', output)
        self.assertIn('~start_joint_positions (pruning_sim.yaml): is required', output)


if __name__ == '__main__':
    rostest.rosrun('pruning_sim', 'check_sim_node', SimNodeCheck)
