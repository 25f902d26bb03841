#!/usr/bin/env python3
"""rostest driver for visp_servo_node: publishes synthetic camera, joint and tracker topics
and checks that every TrackedPoints message gets exactly one ServoState stamped like it and,
during a run only (plus a few holds after it), one JointTrajectory that a real
JointTrajectoryController executes as meant: stamped 0, points ahead of time with their
velocities; that good input moves the arm and bad input only ever holds it, never back to
the measured joints; and that the driver's speed scaling and robot-program topics count."""
import os
import subprocess
import sys
import threading
import unittest

import genpy.dynamic
import roslib.packages
import rospy
import rostest
from pruning_msgs.msg import ServoState, TrackedPoint, TrackedPoints
from pruning_msgs.srv import AbortServo, StartServo
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Bool, Float64
from trajectory_msgs.msg import JointTrajectory

JOINTS = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
          'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint']
Q0 = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]
WIDTH, HEIGHT = 640, 480
TARGET_ID = 1
# ur_dashboard_msgs/msg/SafetyMode.msg, constants in order from 1.
SAFETY_MODES = ['NORMAL', 'REDUCED', 'PROTECTIVE_STOP', 'RECOVERY', 'SAFEGUARD_STOP',
                'SYSTEM_EMERGENCY_STOP', 'ROBOT_EMERGENCY_STOP', 'VIOLATION', 'FAULT',
                'VALIDATE_JOINT_ID', 'UNDEFINED_SAFETY_MODE', 'AUTOMATIC_MODE_SAFEGUARD_STOP',
                'SYSTEM_THREE_POSITION_ENABLING_STOP']
SAFETY_MODE_DEFINITION = ''.join('uint8 %s=%d\n' % (name, value)
                                 for value, name in enumerate(SAFETY_MODES, 1)) + '\nuint8 mode\n'


class VispServoNodeCheck(unittest.TestCase):
    """Feeds the node frame by frame like the lockstep simulator and the tracker do."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_visp_servo_node')
        cls.lock = threading.Lock()
        cls.commands = []   # every JointTrajectory, in arrival order
        cls.states = []
        cls.info_pub = rospy.Publisher('/camera/color/camera_info', CameraInfo, queue_size=1,
                                       latch=True)
        cls.depth_pub = rospy.Publisher('/camera/aligned_depth_to_color/image_raw', Image,
                                        queue_size=5)
        cls.joint_pub = rospy.Publisher('/joint_states', JointState, queue_size=5)
        cls.points_pub = rospy.Publisher('/tracker/points', TrackedPoints, queue_size=5)
        cls.scaling_pub = rospy.Publisher('/speed_scaling_factor', Float64, queue_size=1,
                                          latch=True)
        cls.program_pub = rospy.Publisher('/ur_hardware_interface/robot_program_running', Bool,
                                          queue_size=1, latch=True)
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
               cls.joint_pub.get_num_connections() == 0 or
               cls.scaling_pub.get_num_connections() == 0 or
               cls.program_pub.get_num_connections() == 0) and rospy.Time.now() < deadline:
            rospy.sleep(0.05)
        rospy.sleep(0.3)

    @classmethod
    def on_command(cls, msg):
        with cls.lock:
            cls.commands.append(msg)

    @classmethod
    def on_state(cls, msg):
        with cls.lock:
            cls.states.append(msg)

    def send_frame(self, point=None, stamp=None, depth_mm=500, depth_last=False):
        """Publishes depth + joints at `stamp` (now by default), then the tracked points (with
        depth_last, the depth after the points); returns the one ServoState answering the
        frame and the command that came with it (None when the state says none was sent)."""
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
        joints.position = list(reversed(Q0))   # the arm never moves here: the measured joints lag
        self.joint_pub.publish(joints)
        rospy.sleep(0.03)
        with self.lock:
            commands_before = len(self.commands)
        points = TrackedPoints()
        points.header.stamp = stamp
        points.header.frame_id = 'camera_color_optical_frame'
        if point is not None:
            points.points.append(point)
        self.points_pub.publish(points)
        if depth_last:
            rospy.sleep(0.01)
            self.depth_pub.publish(depth)
        deadline = rospy.Time.now() + rospy.Duration(3.0)
        while rospy.Time.now() < deadline and not rospy.is_shutdown():
            with self.lock:
                if any(s.header.stamp == stamp for s in self.states):
                    break
            rospy.sleep(0.005)
        rospy.sleep(0.05)   # a second answer or the command would arrive by now
        with self.lock:
            states = [s for s in self.states if s.header.stamp == stamp]
            commands = self.commands[commands_before:]
        self.assertEqual(len(states), 1, 'expected exactly one state for the frame stamped '
                         '%d, got %d' % (stamp.to_nsec(), len(states)))
        self.assertEqual(len(commands), 1 if states[0].command_sent else 0,
                         'commands do not match the state\'s command_sent')
        for command in commands:
            self.assertTrue(command.header.stamp.is_zero(), 'a command must be stamped 0 (start on '
                            'arrival), not with an (old) image stamp')
        return states[0], (commands[0] if commands else None)

    def command_of(self, **kwargs):
        state, command = self.send_frame(**kwargs)
        self.assertIsNotNone(command, 'no command for %s (%s)' % (kwargs, state.reason))
        return command

    @staticmethod
    def point(u=420.0, v=300.0, visible=True, confidence=0.9, fresh=True, ident=TARGET_ID):
        p = TrackedPoint()
        p.id, p.u, p.v = ident, u, v
        p.visible, p.confidence, p.fresh = visible, confidence, fresh
        return p

    def assert_hold(self, command, stop, what):
        """A hold: one point at rest, at the planned stop of the last move, never Q0."""
        self.assertEqual(len(command.points), 1, what)
        self.assertEqual(list(command.points[0].velocities), [0.0] * 6, what)
        self.assertEqual(list(command.points[0].positions), stop,
                         '%s must brake to the last move\'s stop' % what)
        self.assertGreaterEqual(command.points[0].time_from_start.to_sec(), 1.0 / 30 - 1e-6)

    def assert_moves(self, command, what, scaling=1.0):
        """A move: the point one period ahead (in the controller's scaled clock) with its
        velocity, then the braking point at rest; returns the braking point."""
        self.assertEqual(len(command.points), 2, what)
        self.assertEqual(list(command.joint_names), JOINTS)
        first, stop = command.points
        delta = max(abs(a - b) for a, b in zip(first.positions, Q0))
        self.assertGreater(delta, 1e-5, '%s must move the arm' % what)
        self.assertLess(delta, 0.15, '%s must move a little' % what)
        self.assertAlmostEqual(first.time_from_start.to_sec(), scaling / 30, places=4)
        self.assertGreater(max(abs(v) for v in first.velocities), 0.0)
        self.assertEqual(list(stop.velocities), [0.0] * 6)
        self.assertGreater(stop.time_from_start, first.time_from_start)
        return list(stop.positions)

    def test_1_commands_only_in_a_run_moves_on_good_input_holds_on_bad(self):
        # Before any run: a state per frame, no command (other controllers may drive the arm).
        for _ in range(3):
            state, command = self.send_frame(self.point())
            self.assertIsNone(command, 'a frame before start must not command the arm')
            self.assertFalse(state.command_sent)
        response = self.start(target_id=TARGET_ID, control_law='nonsense')
        self.assertFalse(response.success)
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        for _ in range(5):
            stop = self.assert_moves(self.command_of(point=self.point()), 'a good frame')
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
            ('a frame stamped in the future',
             dict(point=self.point(), stamp=rospy.Time.now() + rospy.Duration(100.0))),
        ]
        for what, kwargs in bad:
            self.assert_hold(self.command_of(**kwargs), stop, what)
        # Back to good input: moves again (LOST recovers).
        stop = self.assert_moves(self.command_of(point=self.point()), 'a good frame after bad ones')
        # The depth frame arriving after the tracked points is still paired by stamp.
        state, command = self.send_frame(self.point(), depth_last=True)
        stop = self.assert_moves(command, 'a good frame whose depth comes last')
        self.assertAlmostEqual(state.depth, 0.5, places=3)
        # Speed scaling 0.5 (the driver's topic): the controller's clock runs at half speed.
        self.scaling_pub.publish(Float64(0.5))
        rospy.sleep(0.2)
        stop = self.assert_moves(self.command_of(point=self.point()),
                                 'a frame at speed scaling 0.5', scaling=0.5)
        self.scaling_pub.publish(Float64(1.0))
        rospy.sleep(0.2)
        # Depth 0 (no data) is not used: a centred target does not advance, nor crash.
        command = self.command_of(point=self.point(u=320.0, v=240.0), depth_mm=0)
        with self.lock:
            phases = {s.phase_name for s in self.states}
        self.assertIn('ALIGNING', phases)
        self.assertIn('LOST', phases)
        stop = list(command.points[-1].positions)
        # A run that ends by itself (here a FAULT: the tracker repeats itself for longer than
        # safety/fault_timeout) is followed by a few holds (output/holds_after_run: 3), then
        # nothing; an abort ends the commands at once (test_1b).
        state = None
        for _ in range(40):
            state, command = self.send_frame(self.point(fresh=False))
            if state.phase_name == 'FAULT':
                break
            stop = list(command.points[-1].positions)
        self.assertEqual(state.phase_name, 'FAULT')
        for _ in range(3):
            self.assert_hold(self.command_of(point=self.point()), stop, 'a hold after the run')
        for _ in range(3):
            state, command = self.send_frame(self.point())
            self.assertIsNone(command, 'after its holds the servo must stop commanding')
        self.abort(reason='test over')

    def test_1b_a_stopped_robot_program_ends_the_run_as_fault(self):
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        self.assert_moves(self.command_of(point=self.point()), 'a good frame')
        self.program_pub.publish(Bool(False))
        rospy.sleep(0.2)
        state, command = self.send_frame(self.point())
        self.assertEqual(state.phase_name, 'FAULT')
        self.assertIn('robot program', state.reason)
        self.assertEqual(len(command.points), 1, 'a hold')
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertFalse(response.success, 'a start with the program stopped must be refused')
        self.assertIn('robot program', response.message)
        self.program_pub.publish(Bool(True))
        rospy.sleep(0.2)
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        self.assert_moves(self.command_of(point=self.point()), 'a good frame')
        self.abort(reason='test over')
        state, command = self.send_frame(self.point())
        self.assertIsNone(command, 'after an abort the servo sends nothing')
        self.assertEqual(state.phase_name, 'IDLE')

    def test_1c_a_protective_stop_ends_the_run_as_fault(self):
        # ur_dashboard_msgs is not in Debian 12: its SafetyMode, built from its definition,
        # has the type name and md5sum of the driver's.
        safety_type = genpy.dynamic.generate_dynamic(
            'ur_dashboard_msgs/SafetyMode', SAFETY_MODE_DEFINITION)['ur_dashboard_msgs/SafetyMode']
        safety_pub = rospy.Publisher('/ur_hardware_interface/safety_mode', safety_type,
                                     queue_size=1, latch=True)
        deadline = rospy.Time.now() + rospy.Duration(10.0)
        while safety_pub.get_num_connections() == 0 and rospy.Time.now() < deadline:
            rospy.sleep(0.05)
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        self.assert_moves(self.command_of(point=self.point()), 'a good frame')
        safety_pub.publish(safety_type(mode=3))  # PROTECTIVE_STOP
        rospy.sleep(0.2)
        state, command = self.send_frame(self.point())
        self.assertEqual(state.phase_name, 'FAULT')
        self.assertIn('PROTECTIVE_STOP', state.reason)
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertFalse(response.success)
        self.assertIn('PROTECTIVE_STOP', response.message)
        safety_pub.publish(safety_type(mode=1))  # NORMAL
        rospy.sleep(0.2)
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        self.abort(reason='test over')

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
