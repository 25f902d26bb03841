#!/usr/bin/env python3
"""rostest: every link of robot_description can be looked up in tf from world."""
import unittest
import xml.etree.ElementTree as ET

import rospy
import tf2_ros

LOOKUP_TIMEOUT = 15.0  # [s] robot_state_publisher needs a joint_states message first


class EveryFrameIsPublished(unittest.TestCase):
    def test_every_link_reaches_world(self):
        description = rospy.get_param("/robot_description")
        links = [link.get("name") for link in ET.fromstring(description).findall("link")]
        buffer = tf2_ros.Buffer()
        tf2_ros.TransformListener(buffer)
        missing = []
        for link in links:
            try:
                buffer.lookup_transform("world", link, rospy.Time(0),
                                        rospy.Duration(LOOKUP_TIMEOUT))
            except tf2_ros.TransformException as error:
                missing.append("%s (%s)" % (link, error))
        self.assertEqual(missing, [], "frames not in tf: %s. Is robot_state_publisher running "
                                      "and /joint_states published?" % missing)
        self.assertGreater(len(links), 20)


if __name__ == "__main__":
    import rostest
    rospy.init_node("check_tf_frames")
    rostest.rosrun("pruning_description", "every_frame_is_published", EveryFrameIsPublished)
