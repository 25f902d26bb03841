#!/usr/bin/env python3
"""rostest checker of pruning_sim_node: every topic, consistent stamps, lockstep, services."""
import collections
import threading
import time
import unittest

import rospy
import rostest
from pruning_msgs.msg import Contacts, PruningPoints, SimStatus
from pruning_msgs.srv import ListPruningPoints, ResetSim
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

DT = 1.0 / 30.0
JOINTS = ['shoulder_pan_joint', 'shoulder_lift_joint', 'elbow_joint',
          'wrist_1_joint', 'wrist_2_joint', 'wrist_3_joint']
TOPICS = {
    '/camera/color/image_raw': Image,
    '/camera/color/camera_info': CameraInfo,
    '/camera/aligned_depth_to_color/image_raw': Image,
    '/camera/aligned_depth_to_color/camera_info': CameraInfo,
    '/joint_states': JointState,
    '/sim/contacts': Contacts,
    '/sim/status': SimStatus,
}


class SimNodeCheck(unittest.TestCase):
    """Drives the simulator as the servo would and checks what it publishes."""

    @classmethod
    def setUpClass(cls):
        rospy.init_node('check_sim_node')
        cls.lock = threading.Lock()
        cls.by_topic = collections.defaultdict(dict)  # topic -> {stamp_ns: msg}
        cls.color_arrivals = []                       # (wall time, stamp_ns)
        cls.clock = []
        cls.points = []
        for topic, cls_type in TOPICS.items():
            rospy.Subscriber(topic, cls_type, cls.on_msg, callback_args=topic, queue_size=50)
        rospy.Subscriber('/clock', Clock, lambda m: cls.clock.append(m.clock.to_nsec()), queue_size=100)
        rospy.Subscriber('/sim/pruning_points', PruningPoints, lambda m: cls.points.append(m), queue_size=5)
        cls.command_pub = rospy.Publisher('/scaled_pos_joint_traj_controller/command',
                                          JointTrajectory, queue_size=10)

    @classmethod
    def on_msg(cls, msg, topic):
        with cls.lock:
            stamp = msg.header.stamp.to_nsec()
            cls.by_topic[topic][stamp] = msg
            if topic == '/camera/color/image_raw':
                cls.color_arrivals.append((time.time(), stamp))

    def wait_for(self, predicate, timeout):
        end = time.time() + timeout
        while time.time() < end:
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.005)
        return False

    def answer(self, stamp_ns, positions):
        msg = JointTrajectory()
        msg.header.stamp = rospy.Time(int(stamp_ns // 1000000000), int(stamp_ns % 1000000000))
        msg.joint_names = list(reversed(JOINTS))  # by name, not by order
        msg.points = [JointTrajectoryPoint(positions=list(reversed(positions)),
                                           time_from_start=rospy.Duration(DT))]
        self.command_pub.publish(msg)

    def test_node(self):
        self.assertTrue(self.wait_for(lambda: self.points, 30.0), 'no latched /sim/pruning_points')
        self.assertGreater(len(self.points[-1].points), 20)
        # Wait for the command publisher to be connected, then for a first frame.
        self.assertTrue(self.wait_for(lambda: self.command_pub.get_num_connections() > 0, 20.0))
        self.assertTrue(self.wait_for(lambda: self.color_arrivals, 20.0), 'no colour image')
        # Before any command the arm stands at the configured start pose.
        start = rospy.get_param('/pruning_sim/start_joint_positions')
        self.assertTrue(self.wait_for(
            lambda: self.color_arrivals[0][1] in self.by_topic['/joint_states'], 2.0))
        with self.lock:
            js = self.by_topic['/joint_states'][self.color_arrivals[0][1]]
        for name, value in start.items():
            self.assertAlmostEqual(js.position[js.name.index(name)], value, places=6)
        # Lockstep: unanswered, the simulator waits lockstep_timeout (3 s) per frame, then
        # advances and counts a miss. Frame A arrives fresh; B must come ~3 s later, not sooner.
        with self.lock:
            count = len(self.color_arrivals)
        self.assertTrue(self.wait_for(lambda: len(self.color_arrivals) > count, 8.0))
        with self.lock:
            wall_a, stamp_a = self.color_arrivals[-1]
            count = len(self.color_arrivals)
        self.assertTrue(self.wait_for(lambda: len(self.color_arrivals) > count, 8.0),
                        'the bounded lockstep wait never released')
        with self.lock:
            wall_b, current = self.color_arrivals[-1]
            self.assertEqual(len(self.color_arrivals), count + 1)
        self.assertGreater(wall_b - wall_a, 2.5, 'lockstep advanced without an answer')
        self.assertLess(wall_b - wall_a, 5.0)
        self.assertAlmostEqual((current - stamp_a) * 1e-9, DT, delta=1e-6)
        self.assertTrue(self.wait_for(lambda: current in self.by_topic['/sim/status'] and
                                      current in self.by_topic['/joint_states'], 2.0))
        with self.lock:
            self.assertGreaterEqual(self.by_topic['/sim/status'][current].missed_commands, 1)
            js = self.by_topic['/joint_states'][current]
            q0 = [js.position[js.name.index(j)] for j in JOINTS]
        target = list(q0)
        target[0] += 0.05
        # Answer 30 frames at once as they come; each answer must release the next frame.
        stamps = [current]
        for _ in range(30):
            sent = time.time()
            self.answer(stamps[-1], target)
            ok = self.wait_for(lambda: self.color_arrivals[-1][1] > stamps[-1], 2.0)
            self.assertTrue(ok, 'an answered frame did not advance the simulator')
            with self.lock:
                new = self.color_arrivals[-1][1]
            self.assertLess(time.time() - sent, 1.5)
            self.assertAlmostEqual((new - stamps[-1]) * 1e-9, DT, delta=1e-6)
            stamps.append(new)
        time.sleep(0.3)
        with self.lock:
            for stamp in stamps[:-1]:
                for topic in TOPICS:
                    self.assertIn(stamp, self.by_topic[topic], '%s lacks stamp %d' % (topic, stamp))
            self.assertGreaterEqual(max(self.clock), stamps[-1])
            color = self.by_topic['/camera/color/image_raw'][stamps[-1]]
            depth = self.by_topic['/camera/aligned_depth_to_color/image_raw'][stamps[-1]]
            info = self.by_topic['/camera/color/camera_info'][stamps[-1]]
            js = self.by_topic['/joint_states'][stamps[-1]]
            status = self.by_topic['/sim/status'][stamps[-1]]
        self.assertEqual((color.width, color.height, color.encoding), (640, 480, 'rgb8'))
        self.assertEqual((depth.width, depth.height, depth.encoding), (640, 480, '16UC1'))
        self.assertEqual(color.header.frame_id, 'camera_color_optical_frame')
        self.assertAlmostEqual(info.K[0], 615.0)
        self.assertAlmostEqual(info.K[2], 320.0)
        valid = sum(1 for i in range(0, len(depth.data), 2) if depth.data[i] or depth.data[i + 1])
        self.assertGreater(valid, 1000)
        self.assertEqual(status.mode, 'lockstep')
        self.assertGreaterEqual(status.missed_commands, 1)  # the misses above, none since
        self.assertEqual(status.missed_commands, self.by_topic['/sim/status'][current].missed_commands)
        pan = js.position[js.name.index('shoulder_pan_joint')]
        self.assertGreater(pan, q0[0] + 0.01, 'the arm did not follow the command')
        self.assertLessEqual(pan, target[0] + 1e-6)

        rospy.wait_for_service('/sim/list_pruning_points', 10.0)
        listed = rospy.ServiceProxy('/sim/list_pruning_points', ListPruningPoints)(True)
        self.assertGreaterEqual(len(listed.points), 2)
        for p in listed.points:
            self.assertTrue(p.visible and p.in_view)
            self.assertTrue(-0.5 <= p.u < 639.5 and -0.5 <= p.v < 479.5)
            self.assertGreater(p.depth, 0.2)
        n_before = len(self.points)
        old = self.points[-1].points[0].position
        reset = rospy.ServiceProxy('/sim/reset', ResetSim)(5, [], [])
        self.assertTrue(reset.success, reset.message)
        self.assertTrue(self.wait_for(lambda: len(self.points) > n_before, 10.0))
        self.assertNotEqual(self.points[-1].points[0].position, old)
        bad = rospy.ServiceProxy('/sim/reset', ResetSim)(5, ['no_such_joint'], [0.0])
        self.assertFalse(bad.success)


if __name__ == '__main__':
    rostest.rosrun('pruning_sim', 'check_sim_node', SimNodeCheck)
