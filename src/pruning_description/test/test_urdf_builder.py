"""The URDF generator and the shipped configuration files (no ROS master needed)."""
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml

from pruning_description import urdf_builder


def parse(text):
    return ET.fromstring(text.split("\n", 2)[2])


def test_committed_urdf_is_the_generator_output():
    with open(urdf_builder.COMMITTED_URDF) as stream:
        committed = stream.read()
    assert committed == urdf_builder.build_urdf(), (
        "urdf/ur5e_pruning.urdf is stale: "
        "run scripts/generate_urdf --output urdf/ur5e_pruning.urdf")


def test_tcp_distance_is_one_parameter():
    robot = parse(urdf_builder.build_urdf(tcp_distance=0.25))
    joint = robot.find("joint[@name='color_optical-pruner_tcp']")
    assert joint.find("parent").get("link") == "camera_color_optical_frame"
    assert [float(v) for v in joint.find("origin").get("xyz").split()] == [0.0, 0.0, 0.25]


def test_the_tool_urdf_holds_the_tool_side_of_the_full_one_and_nothing_else():
    tool = parse(urdf_builder.build_tool_urdf())
    full = parse(urdf_builder.build_urdf())
    tool_joints = {j.get("name"): j for j in tool.findall("joint")}
    assert {j.find("parent").get("link") for j in tool_joints.values()} - {"tool0"} <= {
        j.find("child").get("link") for j in tool_joints.values()}  # a tree rooted at tool0
    assert "shoulder_pan_joint" not in tool_joints and "world-base_link" not in tool_joints
    links = {link.get("name") for link in tool.findall("link")}
    assert {"tool0", "camera_color_optical_frame", "pruner_tcp", "shear_link"} <= links
    assert "base_link" not in links
    for name, joint in tool_joints.items():  # the same frames as in the full description
        twin = full.find("joint[@name='%s']" % name)
        assert twin is not None, name
        assert ET.tostring(twin.find("origin")) == ET.tostring(joint.find("origin")), name


def test_a_camera_calibration_moves_the_optical_frame_to_the_measured_pose(tmp_path):
    measured = {"xyz": [-0.058, 0.0162, 0.0471], "rpy": [0.01, -0.02, -1.5508]}
    path = tmp_path / "camera_calibration.yaml"
    path.write_text(yaml.safe_dump({"camera_color_optical_frame_in_tool0": measured}))
    robot = parse(urdf_builder.build_urdf(camera_calibration=str(path)))

    # Compose tool0 -> camera_link -> colour -> optical from the generated joints.
    def pose_of(name):
        origin = robot.find("joint[@name='%s']" % name).find("origin")
        xyz = [float(v) for v in origin.get("xyz").split()]
        rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
        pose = np.eye(4)
        pose[:3, :3] = urdf_builder.matrix_from_rpy(rpy)
        pose[:3, 3] = xyz
        return pose
    chain = pose_of("tool0-camera_bracket") @ pose_of("camera_bracket-camera_link") @ \
        pose_of("camera_link-color") @ pose_of("color-color_optical")
    expected = np.eye(4)
    expected[:3, :3] = urdf_builder.matrix_from_rpy(measured["rpy"])
    expected[:3, 3] = measured["xyz"]
    assert np.allclose(chain, expected, atol=1e-9)
    # The nominal mount is the default: the committed URDF does not change.
    assert urdf_builder.build_urdf(camera_calibration=None) == urdf_builder.build_urdf()
    path.write_text("camera_color_optical_frame_in_tool0: {xyz: [1, 2]}\n")
    with pytest.raises(ValueError, match="camera_color_optical_frame_in_tool0"):
        urdf_builder.build_urdf(camera_calibration=str(path))


@pytest.mark.parametrize("bad", [0.0, -0.1])
def test_non_positive_tcp_distance_is_refused(bad):
    with pytest.raises(ValueError, match="tcp_distance"):
        urdf_builder.build_urdf(tcp_distance=bad)


def test_every_shipped_config_file_loads_with_its_keys():
    config_dir = urdf_builder.CONFIG_DIR
    names = sorted(os.listdir(config_dir))
    assert names == ["d435_640x480.yaml", "ur5e_joint_limits.yaml", "ur5e_kinematics.yaml"]
    camera = urdf_builder.load_yaml(os.path.join(config_dir, "d435_640x480.yaml"))
    assert (camera["image_width"], camera["image_height"]) == (640, 480)
    hfov = math.degrees(2 * math.atan(camera["image_width"] / 2 / camera["fx"]))
    assert 54.0 < hfov < 56.0
    assert 0.1 < camera["depth"]["min_z"] < camera["depth"]["max_z"]
    limits = urdf_builder.load_yaml(urdf_builder.JOINT_LIMITS_YAML)["joints"]
    assert sorted(limits) == sorted(urdf_builder.ARM_JOINTS)
    for name, joint in limits.items():
        assert joint["min_position"] < joint["max_position"], name
        assert joint["max_velocity"] > 0 and joint["max_acceleration"] > 0, name
    kinematics = urdf_builder.load_yaml(urdf_builder.KINEMATICS_YAML)
    assert all(len(kinematics["dh"][key]) == 6 for key in ("d", "a", "alpha"))


def test_every_link_has_a_parent_except_world():
    robot = parse(urdf_builder.build_urdf())
    links = {link.get("name") for link in robot.findall("link")}
    children = [joint.find("child").get("link") for joint in robot.findall("joint")]
    assert len(children) == len(set(children))
    assert links - set(children) == {"world"}


def test_geometry_is_primitive_only():
    robot = parse(urdf_builder.build_urdf())
    assert robot.findall(".//mesh") == []
    for link in ("shoulder_link", "upper_arm_link", "forearm_link", "wrist_3_link",
                 "camera_link", "shear_link", "warthog_base_link"):
        assert robot.findall("link[@name='%s']/collision" % link), link


def test_missing_joint_limits_are_named(tmp_path):
    limits = yaml.safe_load(open(urdf_builder.JOINT_LIMITS_YAML))
    del limits["joints"]["elbow_joint"]
    path = tmp_path / "limits.yaml"
    path.write_text(yaml.safe_dump(limits))
    with pytest.raises(ValueError, match="elbow_joint"):
        urdf_builder.build_urdf(limits_path=str(path))
