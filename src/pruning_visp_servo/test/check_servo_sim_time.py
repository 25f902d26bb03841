#!/usr/bin/env python3
"""rostest driver for visp_servo_node under simulated time (servo_sim_time.test): a cycle
waits for the depth frame of its own stamp however late it comes on the wall clock, and
runs without it only when a newer depth frame or newer tracked points show that it will not
come (docs/controller.md, "Inputs"). The wall-clock wait (input/depth_wait, 50 ms) would
have run these cycles without depth: what a loaded machine did to reruns."""
import math
import sys
import threading
import time
import unittest

import rospy
import rostest
from check_visp_servo_node import (Q0, TARGET_ID, VispServoNodeCheck, camera_info,
                                   depth_image)
from pruning_description.urdf_builder import ARM_JOINTS
from pruning_msgs.msg import ServoState, TrackedPoints
from pruning_msgs.srv import AbortServo, StartServo
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState

PERIOD = 1.0 / 30
LATE = 0.4  # [s] wall clock: eight times input/depth_wait


class ServoSimTimeCheck(unittest.TestCase):
    """Plays the lockstep simulator by hand: /clock, joints, tracked points, then depth."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_servo_sim_time')
        cls.lock = threading.Lock()
        cls.states = []
        cls.clock_pub = rospy.Publisher('/clock', Clock, queue_size=10)
        cls.info_pub = rospy.Publisher('/camera/color/camera_info', CameraInfo, queue_size=1,
                                       latch=True)
        cls.depth_pub = rospy.Publisher('/camera/aligned_depth_to_color/image_raw', Image,
                                        queue_size=5)
        cls.joint_pub = rospy.Publisher('/joint_states', JointState, queue_size=5)
        cls.points_pub = rospy.Publisher('/tracker/points', TrackedPoints, queue_size=5)
        rospy.Subscriber('/servo/state', ServoState, cls.on_state)
        cls.sim_time = 100.0
        cls.publish_clock()
        cls.wait_for(lambda: all(p.get_num_connections() > 0 for p in (
            cls.clock_pub, cls.depth_pub, cls.joint_pub, cls.points_pub)), 30.0,
            'visp_servo_node did not subscribe to its inputs within 30 s')
        # rospy's service calls wait on the wall clock, not on /clock.
        rospy.wait_for_service('/servo/start', timeout=30.0)
        cls.start = rospy.ServiceProxy('/servo/start', StartServo)
        cls.abort = rospy.ServiceProxy('/servo/abort', AbortServo)

    @classmethod
    def on_state(cls, msg):
        with cls.lock:
            cls.states.append(msg)

    @staticmethod
    def wait_for(condition, timeout, what):
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise AssertionError(what)
            time.sleep(0.005)

    @classmethod
    def publish_clock(cls):
        cls.clock_pub.publish(Clock(clock=rospy.Time.from_sec(cls.sim_time)))

    def next_frame(self):
        """Advances the simulated clock one period and publishes the joints of that moment;
        returns the frame's stamp."""
        type(self).sim_time += PERIOD
        self.publish_clock()
        stamp = rospy.Time.from_sec(self.sim_time)
        joints = JointState()
        joints.header.stamp = stamp
        joints.name, joints.position = list(ARM_JOINTS), Q0
        self.joint_pub.publish(joints)
        return stamp

    def publish_depth(self, stamp, depth_mm=500):
        self.depth_pub.publish(depth_image(stamp, depth_mm))

    def publish_points(self, stamp):
        points = TrackedPoints()
        points.header.stamp = stamp
        points.header.frame_id = 'camera_color_optical_frame'
        points.points.append(VispServoNodeCheck.point())
        self.points_pub.publish(points)

    def states_for(self, stamp):
        with self.lock:
            return [s for s in self.states if s.header.stamp == stamp]

    def answer(self, stamp):
        """The one state answering the frame stamped `stamp` (waits for it)."""
        self.wait_for(lambda: self.states_for(stamp), 5.0,
                      'no servo state for the frame stamped %d' % stamp.to_nsec())
        time.sleep(0.05)  # a second answer would be here by now
        states = self.states_for(stamp)
        self.assertEqual(len(states), 1, 'one state per frame')
        return states[0]

    def assert_unanswered_for(self, stamp, seconds, why):
        time.sleep(seconds)
        self.assertEqual(self.states_for(stamp), [], why)

    def publish_camera_info(self, fx):
        self.info_pub.publish(camera_info(fx))

    def test_depth_after_a_long_wall_clock_wait_is_still_the_cycles_depth(self):
        # Without a (valid) camera_info a run is refused, saying so (docs/bad_input.md).
        self.next_frame()
        response = self.start(target_id=TARGET_ID, control_law='ibvs')
        self.assertFalse(response.success)
        self.assertIn('no valid camera_info', response.message)
        self.publish_camera_info(fx=0.0)
        time.sleep(0.3)  # latched: the node has it by now, and must not take it
        response = self.start(target_id=TARGET_ID, control_law='ibvs')
        self.assertFalse(response.success)
        self.assertIn('no valid camera_info', response.message)
        self.publish_camera_info(fx=615.0)
        deadline = time.monotonic() + 10.0
        while True:  # a start needs the joint states: until they are in, it is refused
            self.next_frame()
            response = self.start(target_id=TARGET_ID, control_law='ibvs')
            if response.success or time.monotonic() > deadline:
                break
            time.sleep(0.05)
        self.assertTrue(response.success, response.message)
        for _ in range(3):  # frames in order: each answered with its depth
            stamp = self.next_frame()
            self.publish_depth(stamp)
            self.publish_points(stamp)
            self.assertAlmostEqual(self.answer(stamp).depth, 0.5, places=3)

        # The depth comes LATE seconds after the points: the cycle waits for it.
        stamp = self.next_frame()
        self.publish_points(stamp)
        self.assert_unanswered_for(stamp, LATE, 'under simulated time the cycle must wait for '
                                   'its depth frame, not for input/depth_wait on the wall clock')
        self.publish_depth(stamp, depth_mm=480)
        self.assertAlmostEqual(self.answer(stamp).depth, 0.48, places=3)

        # A newer depth frame: the awaited one will not come; the cycle runs without depth.
        stamp = self.next_frame()
        self.publish_points(stamp)
        self.assert_unanswered_for(stamp, LATE, 'waits for its depth')
        newer = self.next_frame()
        self.publish_depth(newer)
        self.assertTrue(math.isnan(self.answer(stamp).depth), 'run without its depth')

        # Newer tracked points: the simulator has moved on; the older cycle runs first,
        # without depth, and the newer one waits for its own depth.
        older = self.next_frame()
        self.publish_points(older)
        self.assert_unanswered_for(older, LATE, 'waits for its depth')
        newer = self.next_frame()
        self.publish_points(newer)
        self.assertTrue(math.isnan(self.answer(older).depth), 'run without its depth')
        self.assert_unanswered_for(newer, LATE, 'the newer cycle waits for its own depth')
        self.publish_depth(newer)
        self.assertAlmostEqual(self.answer(newer).depth, 0.5, places=3)
        self.abort(reason='test over')


if __name__ == '__main__':
    rostest.rosrun('pruning_visp_servo', 'servo_sim_time_check', ServoSimTimeCheck, sys.argv)
