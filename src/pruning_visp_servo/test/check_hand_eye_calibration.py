#!/usr/bin/env python3
"""rostest checker of hand_eye_calibration_node against the simulator
(tests/hand_eye_calibration.test): jogs the arm to views of the simulator's chessboard, captures
each, solves, and compares the written camera mount with the URDF's tool0 ->
camera_color_optical_frame."""
import math
import subprocess
import time
import unittest

import numpy as np
import roslib.packages
import rospy
import rostest
import tf2_ros
import yaml
from pruning_description.urdf_builder import ARM_JOINTS
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint


class HandEyeCalibrationCheck(unittest.TestCase):
    def setUp(self):
        self.joints = None
        rospy.Subscriber('/joint_states', JointState, self.on_joints)
        self.command = rospy.Publisher('/scaled_pos_joint_traj_controller/command',
                                       JointTrajectory, queue_size=1)
        self.buffer = tf2_ros.Buffer()
        self.listener = tf2_ros.TransformListener(self.buffer)
        for name in ('capture', 'solve'):
            rospy.wait_for_service('/hand_eye_calibration/' + name, 60.0)
        self.capture = rospy.ServiceProxy('/hand_eye_calibration/capture', Trigger)
        self.solve = rospy.ServiceProxy('/hand_eye_calibration/solve', Trigger)

    def on_joints(self, msg):
        self.joints = dict(zip(msg.name, msg.position))

    def move_to(self, q):
        deadline = time.time() + 20.0
        while self.command.get_num_connections() == 0 and time.time() < deadline:
            time.sleep(0.05)
        trajectory = JointTrajectory(joint_names=list(ARM_JOINTS))
        trajectory.points = [JointTrajectoryPoint(positions=list(q),
                                                  time_from_start=rospy.Duration(1.0))]
        self.command.publish(trajectory)
        while time.time() < deadline:
            if self.joints and max(abs(self.joints[j] - v) for j, v in zip(ARM_JOINTS, q)) < 1e-5:
                time.sleep(0.3)  # a frame or two taken at rest
                return
            time.sleep(0.05)
        self.fail('the arm did not reach a view')

    def test_calibration(self):
        start = rospy.get_param('/pruning_sim/start_joint_positions')
        q0 = [start[j] for j in ARM_JOINTS]
        self.assertFalse(self.solve().success, 'solving without views must be refused')
        # 24 views on a fixed pattern, the wrist turned about its three axes; a view that does
        # not show the whole board is refused by ~capture and skipped, as a person would.
        captured = 0
        for k in range(24):
            a = 2 * math.pi * k / 24
            q = list(q0)
            q[0] += 0.05 * math.sin(2 * a)
            q[3] += 0.22 * math.cos(a)
            q[4] += 0.22 * math.sin(a)
            q[5] += 0.45 * math.sin(2 * a + 0.5)
            self.move_to(q)
            captured += self.capture().success
        self.assertGreaterEqual(captured, 12)
        response = self.solve()
        self.assertTrue(response.success, response.message)
        output = rospy.get_param('~output')
        with open(output) as stream:
            measured = yaml.safe_load(stream)['camera_color_optical_frame_in_tool0']
        truth = self.buffer.lookup_transform('tool0', 'camera_color_optical_frame', rospy.Time(0),
                                             rospy.Duration(5.0))
        t = truth.transform.translation
        position_error = np.linalg.norm(np.array(measured['xyz']) - np.array([t.x, t.y, t.z]))
        q = truth.transform.rotation
        # URDF rpy: fixed axes x, y, z (R = Rz(y) Ry(p) Rx(r)).
        rotation = (Rotation.from_euler('xyz', measured['rpy']).inv()
                    * Rotation.from_quat([q.x, q.y, q.z, q.w]))
        angle_error = math.degrees(rotation.magnitude())
        rospy.loginfo('hand-eye in the simulator: %.3f mm, %.3f deg (%s)', 1e3 * position_error,
                      angle_error, response.message)
        self.assertLess(position_error, 3e-3)
        self.assertLess(angle_error, 1.0)
        # The stack uses it: the URDF generator takes the file.
        generate_urdf = roslib.packages.find_node('pruning_description', 'generate_urdf')
        self.assertTrue(generate_urdf, 'generate_urdf not found: build pruning_description')
        urdf = subprocess.run([generate_urdf[0], '--camera-calibration', output],
                              capture_output=True, text=True, timeout=60)
        self.assertEqual(urdf.returncode, 0, urdf.stderr)
        self.assertIn('camera_color_optical_frame', urdf.stdout)


if __name__ == '__main__':
    rospy.init_node('check_hand_eye_calibration')
    rostest.rosrun('pruning_visp_servo', 'check_hand_eye_calibration', HandEyeCalibrationCheck)
