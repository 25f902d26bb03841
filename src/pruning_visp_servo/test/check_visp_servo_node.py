#!/usr/bin/env python3
"""rostest driver for visp_servo_node: publishes synthetic camera, joint and tracker topics
and checks that every TrackedPoints message gets exactly one ServoState stamped like it and,
during a run only (plus a few holds after it), one JointTrajectory that a real
JointTrajectoryController executes as meant: stamped 0, points ahead of time with their
velocities; that good input moves the arm and bad input only ever holds it, never back to
the measured joints; and that the driver's speed scaling and robot-program topics count.

Every check waits for an event (the state stamped like a frame, a count of commands, a phase);
the deadlines of the waits only bound a hang and are never what is checked."""
import collections
import os
import subprocess
import sys
import threading
import time
import unittest
import warnings

import genpy.dynamic
import numpy as np
import roslib.packages
import rospy
import rostest
from cv_bridge import CvBridge
from pruning_description.urdf_builder import ARM_JOINTS
from pruning_msgs.msg import ServoState, TrackedPoint, TrackedPoints
from pruning_msgs.srv import AbortServo, StartServo
from sensor_msgs.msg import CameraInfo, Image, JointState
from std_msgs.msg import Bool, Float64
from trajectory_msgs.msg import JointTrajectory

Q0 = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]
WIDTH, HEIGHT = 640, 480
TARGET_ID = 1
HANG = 20.0  # [s] deadline of every wait: it only bounds a hang
JOINT_STATE_PERIOD = 0.008  # [s] the driver's joint states, here at 125 Hz (the UR's 500 Hz)
# ur_dashboard_msgs/msg/SafetyMode.msg, constants in order from 1.
SAFETY_MODES = ['NORMAL', 'REDUCED', 'PROTECTIVE_STOP', 'RECOVERY', 'SAFEGUARD_STOP',
                'SYSTEM_EMERGENCY_STOP', 'ROBOT_EMERGENCY_STOP', 'VIOLATION', 'FAULT',
                'VALIDATE_JOINT_ID', 'UNDEFINED_SAFETY_MODE', 'AUTOMATIC_MODE_SAFEGUARD_STOP',
                'SYSTEM_THREE_POSITION_ENABLING_STOP']
SAFETY_MODE_DEFINITION = ''.join('uint8 %s=%d\n' % (name, value)
                                 for value, name in enumerate(SAFETY_MODES, 1)) + '\nuint8 mode\n'


def camera_info(fx=615.0):
    """The colour camera's info, principal point at the image centre (fx 0: unusable)."""
    info = CameraInfo()
    info.header.frame_id = 'camera_color_optical_frame'
    info.width, info.height = WIDTH, HEIGHT
    info.K = [fx, 0.0, 320.0, 0.0, fx, 240.0, 0.0, 0.0, 1.0]
    return info


def depth_image(stamp, depth_mm=500):
    """An aligned depth frame of one depth everywhere (16UC1, millimetres)."""
    depth = CvBridge().cv2_to_imgmsg(np.full((HEIGHT, WIDTH), int(depth_mm), np.uint16),
                                     encoding='16UC1')
    depth.header.stamp = stamp
    depth.header.frame_id = 'camera_color_optical_frame'
    return depth


def wait_until(condition, what, timeout=HANG):
    """Waits until condition() holds; fails naming `what` when the hang guard runs out."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > deadline or rospy.is_shutdown():
            raise AssertionError('%s (waited %.0f s)' % (what, timeout))
        time.sleep(0.002)


class VispServoNodeCheck(unittest.TestCase):
    """Feeds the node frame by frame like the lockstep simulator and the tracker do."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_visp_servo_node')
        cls.lock = threading.Lock()
        cls.commands = []   # every JointTrajectory, in arrival order
        cls.states = []
        cls.commands_expected = 0   # the states with command_sent so far
        cls.answered = []           # stamps of the frames sent, each answered by one state
        cls.info_pub = rospy.Publisher('/camera/color/camera_info', CameraInfo, queue_size=1,
                                       latch=True)
        # Unqueued (rospy's only way is queue_size=None, which it warns about): publish()
        # returns once the frame is written to the node's connection, so a frame's depth is on
        # its way before its tracked points are sent. Queued, the 600 kB image was written on
        # a thread of its own and the points overtook it; after the frame stamped in the
        # future (its depth too) the node then rightly ran the cycle without depth.
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', SyntaxWarning)
            cls.depth_pub = rospy.Publisher('/camera/aligned_depth_to_color/image_raw', Image,
                                            queue_size=None)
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
        cls.info_pub.publish(camera_info())
        wait_until(lambda: all(publisher.get_num_connections() > 0 for publisher in (
            cls.points_pub, cls.depth_pub, cls.joint_pub, cls.scaling_pub, cls.program_pub)),
            'visp_servo_node did not subscribe to its inputs')
        # The joint states come as from the driver: all the time, whatever the frames do, so
        # that every cycle has fresh ones however its inputs are ordered on arrival.
        cls.driver_running = True
        cls.driver = threading.Thread(target=cls.publish_joint_states, daemon=True)
        cls.driver.start()

    @classmethod
    def tearDownClass(cls):
        cls.driver_running = False
        cls.driver.join()

    @classmethod
    def publish_joint_states(cls):
        joints = JointState()
        joints.name = list(reversed(ARM_JOINTS))   # by name, not by order
        joints.position = list(reversed(Q0))   # the arm never moves here: the measured joints lag
        while cls.driver_running and not rospy.is_shutdown():
            joints.header.stamp = rospy.Time.now()
            cls.joint_pub.publish(joints)
            time.sleep(JOINT_STATE_PERIOD)

    @classmethod
    def on_command(cls, msg):
        with cls.lock:
            cls.commands.append(msg)

    @classmethod
    def on_state(cls, msg):
        with cls.lock:
            cls.states.append(msg)

    def states_per_frame(self):
        """How many states answered each frame sent (call locked)."""
        stamps = collections.Counter(s.header.stamp for s in self.states)
        return {stamp.to_nsec(): stamps[stamp] for stamp in self.answered}

    def send_frame(self, point=None, stamp=None, depth_mm=500, depth_last=False):
        """Publishes the depth frame at `stamp` (now by default), then the tracked points (with
        depth_last, the depth after the points); returns the one ServoState answering the
        frame and the command that came with it (None when the state says none was sent)."""
        stamp = stamp if stamp is not None else rospy.Time.now()
        depth = depth_image(stamp, depth_mm)
        if not depth_last:
            self.depth_pub.publish(depth)
        points = TrackedPoints()
        points.header.stamp = stamp
        points.header.frame_id = 'camera_color_optical_frame'
        if point is not None:
            points.points.append(point)
        self.points_pub.publish(points)
        if depth_last:
            self.depth_pub.publish(depth)
        with self.lock:
            self.answered.append(stamp)

        def answered():
            with self.lock:
                return any(s.header.stamp == stamp for s in self.states)
        wait_until(answered, 'no state for the frame stamped %d' % stamp.to_nsec())
        with self.lock:
            # The states come in order on one connection: any second answer to this frame or
            # an earlier one, published before this answer, is in by now.
            counts = self.states_per_frame()
            state = next(s for s in self.states if s.header.stamp == stamp)
            type(self).commands_expected += 1 if state.command_sent else 0
            expected = self.commands_expected
        self.assertEqual(set(counts.values()), {1}, 'every frame must get exactly one state '
                         '(frame stamp [ns]: states): %s' % counts)
        # The commands come on a connection of their own: wait until this one's is in.
        wait_until(lambda: len(self.commands) >= expected,
                   'no command for a state that says one was sent')
        with self.lock:
            self.assertEqual(len(self.commands), expected,
                             'commands do not match the states\' command_sent')
            command = self.commands[-1] if state.command_sent else None
        if command is not None:
            self.assertTrue(command.header.stamp.is_zero(), 'a command must be stamped 0 (start on '
                            'arrival), not with an (old) image stamp')
        return state, command

    def start_once_ready(self, waiting_for):
        """/servo/start (the configured law) once the node's answer no longer says it waits for
        `waiting_for` (input it has not received yet: a refused start changes nothing)."""
        responses = []

        def started():
            responses.append(self.start(target_id=TARGET_ID, control_law=''))
            return not any(reason in responses[-1].message for reason in waiting_for)
        wait_until(started, 'the servo still refuses to start: %s' % (
            responses[-1].message if responses else ''))
        return responses[-1]

    def frames_until_phase(self, phase, point):
        """Sends frames of `point` until one is answered in `phase` (the node received an input
        that changes it, or a timeout of its own ran out); returns the (state, command) of
        every frame sent, the last one in `phase`."""
        answers = []

        def in_phase():
            answers.append(self.send_frame(point))
            return answers[-1][0].phase_name == phase
        wait_until(in_phase, 'no frame answered in %s' % phase)
        return answers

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
        self.assertEqual(list(command.joint_names), list(ARM_JOINTS))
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
        response = self.start_once_ready(['no joint_states received yet', 'no valid camera_info'])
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
        # Speed scaling 0.5 (the driver's topic): the controller's clock runs at half speed,
        # from the frame after the node received it on (the frames before move as before).
        self.scaling_pub.publish(Float64(0.5))
        stop = self.moves_once_scaled(0.5, before=1.0)
        self.scaling_pub.publish(Float64(1.0))
        stop = self.moves_once_scaled(1.0, before=0.5)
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
        repeated = self.frames_until_phase('FAULT', self.point(fresh=False))
        for _, command in repeated[:-1]:
            stop = list(command.points[-1].positions)
        for _ in range(3):
            self.assert_hold(self.command_of(point=self.point()), stop, 'a hold after the run')
        for _ in range(3):
            state, command = self.send_frame(self.point())
            self.assertIsNone(command, 'after its holds the servo must stop commanding')
        self.abort(reason='test over')

    def moves_once_scaled(self, scaling, before):
        """Good frames until the node runs at the speed scaling it was sent (`before` until
        then); returns the braking point of the first move at that scaling."""
        moves = []

        def scaled():
            moves.append(self.command_of(point=self.point()))
            return abs(moves[-1].points[0].time_from_start.to_sec() - scaling / 30) < 1e-4
        wait_until(scaled, 'the speed scaling %g never came into force' % scaling)
        for command in moves[:-1]:
            self.assert_moves(command, 'a frame before the new speed scaling', scaling=before)
        return self.assert_moves(moves[-1], 'a frame at speed scaling %g' % scaling,
                                 scaling=scaling)

    def test_1b_a_stopped_robot_program_ends_the_run_as_fault(self):
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        self.assert_moves(self.command_of(point=self.point()), 'a good frame')
        self.program_pub.publish(Bool(False))
        state, command = self.frames_until_phase('FAULT', self.point())[-1]
        self.assertIn('robot program', state.reason)
        self.assertEqual(len(command.points), 1, 'a hold')
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertFalse(response.success, 'a start with the program stopped must be refused')
        self.assertIn('robot program', response.message)
        self.program_pub.publish(Bool(True))
        response = self.start_once_ready(['robot program'])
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
        wait_until(lambda: safety_pub.get_num_connections() > 0,
                   'visp_servo_node did not subscribe to ur_hardware_interface/safety_mode')
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertTrue(response.success, response.message)
        self.assert_moves(self.command_of(point=self.point()), 'a good frame')
        safety_pub.publish(safety_type(mode=3))  # PROTECTIVE_STOP
        state, command = self.frames_until_phase('FAULT', self.point())[-1]
        self.assertIn('PROTECTIVE_STOP', state.reason)
        response = self.start(target_id=TARGET_ID, control_law='')
        self.assertFalse(response.success)
        self.assertIn('PROTECTIVE_STOP', response.message)
        safety_pub.publish(safety_type(mode=1))  # NORMAL
        response = self.start_once_ready(['PROTECTIVE_STOP'])
        self.assertTrue(response.success, response.message)
        self.abort(reason='test over')
        # The frame after the abort (its state also shows that no frame got a second one).
        state, command = self.send_frame(self.point())
        self.assertIsNone(command, 'after an abort the servo sends nothing')
        self.assertEqual(state.phase_name, 'IDLE')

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
