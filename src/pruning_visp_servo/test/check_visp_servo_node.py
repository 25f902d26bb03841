#!/usr/bin/env python3
"""rostest driver for visp_servo_node: publishes synthetic camera, joint and tracker topics
and checks that every TrackedPoints message gets exactly one JointTrajectory stamped like it,
that good input moves the arm and bad input only ever holds it."""
import math
import os
import subprocess
import sys
import threading
import unittest

import roslib.packages
import rospy
import rostest
from pruning_msgs.msg import ServoState, TrackedPoint, TrackedPoints
from pruning_msgs.srv import AbortServo, StartServo
from sensor_msgs.msg import CameraInfo, Image, JointState
from trajectory_msgs.msg import JointTrajectory

JOINTS = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
          'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint']
Q0 = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]
WIDTH, HEIGHT = 640, 480
TARGET_ID = 1


class VispServoNodeCheck(unittest.TestCase):
    """Feeds the node frame by frame like the lockstep simulator and the tracker do."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_visp_servo_node')
        cls.lock = threading.Lock()
        cls.commands = {}   # stamp (ns) -> list of JointTrajectory
        cls.states = []
        cls.info_pub = rospy.Publisher('/camera/color/camera_info', CameraInfo, queue_size=1,
                                       latch=True)
        cls.depth_pub = rospy.Publisher('/camera/aligned_depth_to_color/image_raw', Image,
                                        queue_size=5)
        cls.joint_pub = rospy.Publisher('/joint_states', JointState, queue_size=5)
        cls.points_pub = rospy.Publisher('/tracker/points', TrackedPoints, queue_size=5)
        rospy.Subscriber('/scaled_pos_joint_traj_controller/command', JointTrajectory,
                         cls.on_command)
        rospy.Subscriber('/servo/state', ServoState, cls.on_state)
        try:
            rospy.wait_for_service('/servo/start', timeout=30.0)
        except rospy.ROSException:
            raise AssertionError('visp_servo_node did not offer /servo/start within 30 s: '
                                 'is it built and does it start with the shipped YAML?')
        cls.start = rospy.ServiceProxy('/servo/start', StartServo)
        cls.abort = rospy.ServiceProxy('/servo/abort', AbortServo)
        info = CameraInfo()
        info.header.frame_id = 'camera_color_optical_frame'
        info.width, info.height = WIDTH, HEIGHT
        info.K = [615.0, 0.0, 320.0, 0.0, 615.0, 240.0, 0.0, 0.0, 1.0]
        cls.info_pub.publish(info)
        deadline = rospy.Time.now() + rospy.Duration(10.0)
        while (cls.points_pub.get_num_connections() == 0 or
               cls.depth_pub.get_num_connections() == 0 or
               cls.joint_pub.get_num_connections() == 0) and rospy.Time.now() < deadline:
            rospy.sleep(0.05)
        rospy.sleep(0.3)

    @classmethod
    def on_command(cls, msg):
        with cls.lock:
            cls.commands.setdefault(msg.header.stamp.to_nsec(), []).append(msg)

    @classmethod
    def on_state(cls, msg):
        with cls.lock:
            cls.states.append(msg)

    def send_frame(self, point=None, stamp=None, depth_mm=500, depth_last=False):
        """Publishes depth + joints at `stamp` (now by default), then the tracked points (with
        depth_last, the depth after the points); returns the single command answering it."""
        now = rospy.Time.now()
        stamp = stamp if stamp is not None else now
        depth = Image()
        depth.header.stamp = stamp
        depth.header.frame_id = 'camera_color_optical_frame'
        depth.width, depth.height = WIDTH, HEIGHT
        depth.encoding = '16UC1'
        depth.step = 2 * WIDTH
        depth.data = (int(depth_mm).to_bytes(2, 'little')) * (WIDTH * HEIGHT)
        if not depth_last:
            self.depth_pub.publish(depth)
        joints = JointState()
        joints.header.stamp = now
        joints.name = list(reversed(JOINTS))   # by name, not by order
        joints.position = list(reversed(Q0))
        self.joint_pub.publish(joints)
        rospy.sleep(0.03)
        points = TrackedPoints()
        points.header.stamp = stamp
        points.header.frame_id = 'camera_color_optical_frame'
        if point is not None:
            points.points.append(point)
        self.points_pub.publish(points)
        if depth_last:
            rospy.sleep(0.01)
            self.depth_pub.publish(depth)
        key = stamp.to_nsec()
        deadline = rospy.Time.now() + rospy.Duration(3.0)
        while rospy.Time.now() < deadline and not rospy.is_shutdown():
            with self.lock:
                if key in self.commands:
                    break
            rospy.sleep(0.005)
        rospy.sleep(0.05)   # a second answer would arrive by now
        with self.lock:
            answers = list(self.commands.get(key, []))
        self.assertEqual(len(answers), 1, 'expected exactly one command for the frame stamped '
                         '%d, got %d' % (key, len(answers)))
        return answers[0]

    @staticmethod
    def point(u=420.0, v=300.0, visible=True, confidence=0.9, fresh=True, ident=TARGET_ID):
        p = TrackedPoint()
        p.id, p.u, p.v = ident, u, v
        p.visible, p.confidence, p.fresh = visible, confidence, fresh
        return p

    def assert_hold(self, command, what):
        self.assertEqual(len(command.points), 1, what)
        self.assertEqual(list(command.points[0].positions), Q0,
                         '%s must hold the current joints' % what)

    def assert_moves(self, command, what):
        self.assertEqual(len(command.points), 1, what)
        self.assertEqual(list(command.joint_names), JOINTS)
        delta = max(abs(a - b) for a, b in zip(command.points[0].positions, Q0))
        self.assertGreater(delta, 1e-5, '%s must move the arm' % what)
        self.assertLess(delta, 0.15, '%s must move a little' % what)
        self.assertAlmostEqual(command.points[0].time_from_start.to_sec(), 1.0 / 30, places=3)

    def test_1_one_command_per_frame_moves_on_good_input_holds_on_bad(self):
        # Before any run: holds.
        for _ in range(3):
            self.assert_hold(self.send_frame(self.point()), 'a frame before start')
        response = self.start(target_id=TARGET_ID, control_law='nonsense')
        self.assertFalse(response.success)
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        for _ in range(5):
            self.assert_moves(self.send_frame(self.point()), 'a good frame')
        bad = [
            ('an invisible point', dict(point=self.point(visible=False))),
            ('a low-confidence point', dict(point=self.point(confidence=0.05))),
            ('a NaN pixel', dict(point=self.point(u=float('nan')))),
            ('a pixel outside the image', dict(point=self.point(u=700.0))),
            ('a repeated (not fresh) estimate', dict(point=self.point(fresh=False))),
            ('another id', dict(point=self.point(ident=99))),
            ('no point', dict(point=None)),
            ('a stale frame', dict(point=self.point(),
                                   stamp=rospy.Time.now() - rospy.Duration(2.0))),
        ]
        for what, kwargs in bad:
            self.assert_hold(self.send_frame(**kwargs), what)
        # Back to good input: moves again (LOST recovers).
        self.assert_moves(self.send_frame(self.point()), 'a good frame after bad ones')
        # The depth frame arriving after the tracked points is still paired by stamp.
        command = self.send_frame(self.point(), depth_last=True)
        self.assert_moves(command, 'a good frame whose depth comes last')
        with self.lock:
            state = [s for s in self.states if s.header.stamp == command.header.stamp]
        self.assertEqual(len(state), 1)
        self.assertAlmostEqual(state[0].depth, 0.5, places=3)
        # Depth 0 (no data) is not used: a centred target does not advance, nor crash.
        command = self.send_frame(self.point(u=320.0, v=240.0), depth_mm=0)
        self.assertEqual(len(command.points), 1)
        with self.lock:
            phases = {s.phase_name for s in self.states}
        self.assertIn('ALIGNING', phases)
        self.assertIn('LOST', phases)
        response = self.abort(reason='test over')
        self.assertTrue(response.success)
        self.assert_hold(self.send_frame(self.point()), 'a frame after abort')
        with self.lock:
            last = self.states[-1]
        self.assertEqual(last.phase_name, 'IDLE')

    def test_2_bad_parameter_exits_non_zero_naming_the_key(self):
        binaries = roslib.packages.find_node('pruning_visp_servo', 'visp_servo_node')
        self.assertTrue(binaries, 'visp_servo_node not found: build the package')
        env = dict(os.environ)
        result = subprocess.run(
            [binaries[0], '__name:=bad_servo',
             '_paper/gain_lateral:=-1.0', '_control_law:=pid'],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=60, env=env)
        output = result.stdout.decode(errors='replace')
        self.assertNotEqual(result.returncode, 0, output)
        self.assertIn('~paper/gain_lateral (visp_servo.yaml)', output)
        self.assertIn('~control_law (visp_servo.yaml)', output)


if __name__ == '__main__':
    rostest.rosrun('pruning_visp_servo', 'visp_servo_node_check', VispServoNodeCheck, sys.argv)
