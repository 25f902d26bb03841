"""Builds the plain URDF of the pruning robot: UR5e + D435 + shear + Warthog base.

Debian 12 has no xacro, so this module plays its role: it reads the kinematics and limit
YAML files of this package and writes one URDF string. The committed
``urdf/ur5e_pruning.urdf`` is its output with the default configuration (a test keeps the
two identical); launch files call ``scripts/generate_urdf`` only to change ``tcp_distance``.

Frame names follow ur_description (base_link, base, shoulder_link ... wrist_3_link, flange,
tool0) and realsense2_camera (camera_link, camera_color_frame, camera_color_optical_frame,
camera_depth_frame, camera_depth_optical_frame). Poses are written ``aMb``: pose of b in a.
"""
import math
import os
import xml.etree.ElementTree as ET

import numpy as np
import yaml

PACKAGE_DIR = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))
CONFIG_DIR = os.path.join(PACKAGE_DIR, "config")
KINEMATICS_YAML = os.path.join(CONFIG_DIR, "ur5e_kinematics.yaml")
JOINT_LIMITS_YAML = os.path.join(CONFIG_DIR, "ur5e_joint_limits.yaml")
COMMITTED_URDF = os.path.join(PACKAGE_DIR, "urdf", "ur5e_pruning.urdf")

ARM_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
              "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
ARM_LINKS = ("shoulder_link", "upper_arm_link", "forearm_link",
             "wrist_1_link", "wrist_2_link", "wrist_3_link")

HALF_PI = math.pi / 2

# D435 housing (90 x 25 x 25 mm); camera_link (the depth origin) is on its front face.
D435_SIZE = (0.025, 0.090, 0.025)
# realsense2_camera's colour imager sits 15 mm to the left (+y of camera_link) of the depth one.
D435_COLOR_OFFSET_Y = 0.015
# realsense convention: optical frame (z forward, x right, y down) from a body frame
# (x forward, y left, z up).
OPTICAL_RPY = (-HALF_PI, 0.0, -HALF_PI)


def load_yaml(path):
    with open(path) as stream:
        return yaml.safe_load(stream)


def dh_joint_origins(dh):
    """ur_description's joint origins (xyz, rpy) that reproduce the standard DH chain.

    Each DH link is Rz(q) Tz(d) Tx(a) Rx(alpha); ur_description moves Tx(a) Rx(alpha) of
    link i into the origin of joint i+1, which gives these closed forms.
    """
    d, a, alpha = dh["d"], dh["a"], dh["alpha"]
    origins = [((0.0, 0.0, d[0]), (0.0, 0.0, 0.0))]
    for i in range(1, 6):
        # Tx(a_{i-1}) Rx(alpha_{i-1}) then Tz(d_i), expressed in the previous link frame.
        ca, sa = math.cos(alpha[i - 1]), math.sin(alpha[i - 1])
        xyz = (a[i - 1], -sa * d[i], ca * d[i])
        origins.append((xyz, (alpha[i - 1], 0.0, 0.0)))
    return origins


def rpy_from_matrix(rotation):
    """Fixed-axis roll, pitch, yaw (URDF convention R = Rz(y) Ry(p) Rx(r))."""
    pitch = math.atan2(-rotation[2, 0], math.hypot(rotation[0, 0], rotation[1, 0]))
    roll = math.atan2(rotation[2, 1], rotation[2, 2])
    yaw = math.atan2(rotation[1, 0], rotation[0, 0])
    return roll, pitch, yaw


def _fmt(values):
    return " ".join(repr(round(float(v), 12) + 0.0) for v in values)


class UrdfWriter:
    """Appends links and joints to a <robot> element with compact helpers."""

    def __init__(self, name):
        self.robot = ET.Element("robot", name=name)
        material = ET.SubElement(self.robot, "material", name="ur_grey")
        ET.SubElement(material, "color", rgba="0.7 0.7 0.7 1")
        for name, rgba in (("ur_blue", "0.2 0.4 0.7 1"), ("d435_black", "0.1 0.1 0.1 1"),
                           ("shear_steel", "0.8 0.8 0.85 1"), ("warthog_yellow", "0.9 0.75 0.1 1")):
            ET.SubElement(ET.SubElement(self.robot, "material", name=name), "color", rgba=rgba)

    def link(self, name, shapes=(), material="ur_grey", mass=None):
        """shapes: (kind, size, xyz, rpy) with kind 'box' (size = x y z) or 'cylinder'
        (size = radius, length); the same geometry is used for visual and collision."""
        link = ET.SubElement(self.robot, "link", name=name)
        if mass is not None:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "mass", value=repr(mass))
            ET.SubElement(inertial, "origin", xyz="0 0 0", rpy="0 0 0")
            # A point-like inertia: the kinematic simulator never integrates dynamics.
            ET.SubElement(inertial, "inertia", ixx="0.01", ixy="0", ixz="0",
                          iyy="0.01", iyz="0", izz="0.01")
        for kind, size, xyz, rpy in shapes:
            for tag in ("visual", "collision"):
                element = ET.SubElement(link, tag)
                ET.SubElement(element, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
                geometry = ET.SubElement(element, "geometry")
                if kind == "box":
                    ET.SubElement(geometry, "box", size=_fmt(size))
                else:
                    ET.SubElement(geometry, "cylinder", radius=repr(size[0]), length=repr(size[1]))
                if tag == "visual":
                    ET.SubElement(element, "material", name=material)
        return link

    def fixed(self, name, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0)):
        return self._joint(name, "fixed", parent, child, xyz, rpy)

    def revolute(self, name, parent, child, xyz, rpy, limits):
        joint = self._joint(name, "revolute", parent, child, xyz, rpy)
        ET.SubElement(joint, "axis", xyz="0 0 1")
        ET.SubElement(joint, "limit", lower=repr(limits["min_position"]),
                      upper=repr(limits["max_position"]), velocity=repr(limits["max_velocity"]),
                      effort=repr(limits["max_effort"]))
        return joint

    def _joint(self, name, kind, parent, child, xyz, rpy):
        joint = ET.SubElement(self.robot, "joint", name=name, type=kind)
        ET.SubElement(joint, "parent", link=parent)
        ET.SubElement(joint, "child", link=child)
        ET.SubElement(joint, "origin", xyz=_fmt(xyz), rpy=_fmt(rpy))
        return joint

    def to_string(self):
        ET.indent(self.robot, space="  ")
        header = ('<?xml version="1.0"?>\n'
                  "<!-- Generated by pruning_description/scripts/generate_urdf from config/*.yaml."
                  " Do not edit: change the YAML and regenerate. -->\n")
        return header + ET.tostring(self.robot, encoding="unicode") + "\n"


def _along_x(radius, length, x_from, x_to, z):
    """A cylinder whose axis runs along x between two points (arm tubes)."""
    return ("cylinder", (radius, length), ((x_from + x_to) / 2, 0.0, z), (0.0, HALF_PI, 0.0))


def _add_arm(writer, kinematics, limits):
    # Link shapes approximate the UR5e housings (base 149 mm, shoulder/elbow 150 mm,
    # wrists 90 mm diameter); the shoulder and elbow offsets put the tubes where they are.
    shapes = {
        "shoulder_link": [("cylinder", (0.0755, 0.14), (0, 0, 0), (0, 0, 0))],
        "upper_arm_link": [("cylinder", (0.0755, 0.14), (0, 0, 0.07), (0, 0, 0)),
                           _along_x(0.054, 0.425, 0.0, -0.425, 0.138),
                           ("cylinder", (0.0755, 0.14), (-0.425, 0, 0.07), (0, 0, 0))],
        "forearm_link": [_along_x(0.040, 0.3922, 0.0, -0.3922, 0.007),
                         ("cylinder", (0.045, 0.13), (-0.3922, 0, 0.07), (0, 0, 0))],
        "wrist_1_link": [("cylinder", (0.045, 0.11), (0, 0, 0), (HALF_PI, 0, 0))],
        "wrist_2_link": [("cylinder", (0.045, 0.11), (0, 0, 0), (HALF_PI, 0, 0))],
        "wrist_3_link": [("cylinder", (0.045, 0.04), (0, 0, -0.02), (0, 0, 0))],
    }
    masses = (3.761, 8.058, 2.846, 1.37, 1.3, 0.365)
    writer.link("base_link", [("cylinder", (0.0745, 0.09), (0, 0, 0.045), (0, 0, 0))],
                material="ur_blue", mass=4.0)
    # 'base' is the frame of the UR controller: base_link turned by pi about z.
    writer.link("base")
    writer.fixed("base_link-base_fixed_joint", "base_link", "base", rpy=(0, 0, math.pi))
    # As in ur_description: the controller's internal frames have x backwards, so the
    # chain starts from base_link_inertia, which is 'base' (the DH frame 0) by another name.
    writer.link("base_link_inertia")
    writer.fixed("base_link-base_link_inertia", "base_link", "base_link_inertia",
                 rpy=(0, 0, math.pi))
    parent = "base_link_inertia"
    for joint, link, (xyz, rpy), mass in zip(ARM_JOINTS, ARM_LINKS,
                                             dh_joint_origins(kinematics["dh"]), masses):
        writer.link(link, shapes[link], mass=mass)
        writer.revolute(joint, parent, link, xyz, rpy, limits[joint])
        parent = link
    # ur_description: flange has x out of the tool (ROS-I), tool0 has z out of the tool.
    writer.link("flange")
    writer.fixed("wrist_3-flange", "wrist_3_link", "flange", rpy=(0, -HALF_PI, -HALF_PI))
    writer.link("tool0")
    writer.fixed("flange-tool0", "flange", "tool0", rpy=(HALF_PI, 0, HALF_PI))


def matrix_from_rpy(rpy):
    """R = Rz(yaw) Ry(pitch) Rx(roll), the URDF convention."""
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def _pose(xyz, rpy):
    pose = np.eye(4)
    pose[:3, :3] = matrix_from_rpy(rpy)
    pose[:3, 3] = xyz
    return pose


# camera_link -> camera_color_optical_frame, fixed by the D435 (realsense2_camera's frames).
CAMERA_LINK_M_OPTICAL = _pose((0.0, D435_COLOR_OFFSET_Y, 0.0), OPTICAL_RPY)


def camera_mount(kinematics):
    """(xyz, rpy) of camera_link in tool0. Nominal: camera_mount_xyz, looking along tool0 z
    (Ry(-pi/2), camera up = tool0 -x). A hand-eye calibration (camera_calibration: the pose of
    camera_color_optical_frame in tool0, written by pruning_visp_servo's hand_eye_calibration)
    replaces it."""
    calibration = kinematics.get("camera_calibration")
    if not calibration:
        return tuple(kinematics["camera_mount_xyz"]), (0.0, -HALF_PI, 0.0)
    tool0_m_optical = _pose(calibration["xyz"], calibration["rpy"])
    tool0_m_camera_link = tool0_m_optical @ np.linalg.inv(CAMERA_LINK_M_OPTICAL)
    return (tuple(float(v) for v in tool0_m_camera_link[:3, 3]),
            rpy_from_matrix(tool0_m_camera_link[:3, :3]))


def _add_camera_and_shear(writer, kinematics):
    mount, mount_rpy = camera_mount(kinematics)
    writer.link("camera_bracket", [("box", (abs(mount[0]) + 0.02, 0.03, 0.01),
                                    (mount[0] / 2, 0, 0.005), (0, 0, 0))], material="d435_black")
    writer.fixed("tool0-camera_bracket", "tool0", "camera_bracket")
    writer.link("camera_link", [("box", D435_SIZE, (-D435_SIZE[0] / 2, 0, 0), (0, 0, 0))],
                material="d435_black")
    writer.fixed("camera_bracket-camera_link", "camera_bracket", "camera_link", mount, mount_rpy)
    writer.link("camera_color_frame")
    writer.fixed("camera_link-color", "camera_link", "camera_color_frame",
                 (0, D435_COLOR_OFFSET_Y, 0))
    writer.link("camera_color_optical_frame")
    writer.fixed("color-color_optical", "camera_color_frame", "camera_color_optical_frame",
                 rpy=OPTICAL_RPY)
    writer.link("camera_depth_frame")
    writer.fixed("camera_link-depth", "camera_link", "camera_depth_frame")
    writer.link("camera_depth_optical_frame")
    writer.fixed("depth-depth_optical", "camera_depth_frame", "camera_depth_optical_frame",
                 rpy=OPTICAL_RPY)

    # pruner_tcp: on the colour optical axis, tcp_distance in front of the optical centre.
    tcp_distance = float(kinematics["tcp_distance"])
    writer.link("pruner_tcp")
    writer.fixed("color_optical-pruner_tcp", "camera_color_optical_frame", "pruner_tcp",
                 (0, 0, tcp_distance))

    # The shear: a motor body on the tool axis and a blade from its tip to pruner_tcp.
    tcp_in_tool0 = (_pose(mount, mount_rpy) @ CAMERA_LINK_M_OPTICAL
                    @ np.array([0.0, 0.0, tcp_distance, 1.0]))[:3]
    body_length = 0.10
    body_tip = np.array([0.0, 0.0, body_length])
    blade = tcp_in_tool0 - body_tip
    blade_length = float(np.linalg.norm(blade))
    z_axis = blade / blade_length
    x_axis = np.cross([0.0, 1.0, 0.0], z_axis)
    x_axis /= np.linalg.norm(x_axis)
    rotation = np.column_stack([x_axis, np.cross(z_axis, x_axis), z_axis])
    writer.link("shear_link",
                [("cylinder", (0.025, body_length), (0, 0, body_length / 2), (0, 0, 0)),
                 ("box", (0.004, 0.02, blade_length), tuple(body_tip + blade / 2),
                  rpy_from_matrix(rotation))],
                material="shear_steel", mass=1.2)
    writer.fixed("tool0-shear", "tool0", "shear_link")
    # shear_blade: the blade's plane at pruner_tcp (docs/interfaces.md, "Frames"): z = the
    # plane's normal (the blade box's thin axis), x = along the blade toward its tip.
    tool0_r_blade = np.column_stack([z_axis, np.cross(x_axis, z_axis), x_axis])
    tool0_r_tcp = (_pose(mount, mount_rpy) @ CAMERA_LINK_M_OPTICAL)[:3, :3]
    writer.link("shear_blade")
    writer.fixed("pruner_tcp-shear_blade", "pruner_tcp", "shear_blade",
                 rpy=rpy_from_matrix(tool0_r_tcp.T @ tool0_r_blade))


def _add_world_and_warthog(writer, kinematics):
    height = float(kinematics["mount_height"])
    writer.link("world")
    writer.fixed("world-base_link", "world", "base_link", (0, 0, height))
    # Warthog UGV: 1.52 x 1.38 m, chassis from 0.33 m to the deck; 0.3 m-radius wheels.
    chassis_bottom = 0.33
    chassis_height = height - chassis_bottom
    wheels = [("cylinder", (0.30, 0.25), (x, y, 0.30 - height), (HALF_PI, 0, 0))
              for x in (-0.5, 0.5) for y in (-0.57, 0.57)]
    writer.link("warthog_base_link",
                [("box", (1.52, 1.14, chassis_height), (0, 0, -chassis_height / 2), (0, 0, 0))]
                + wheels, material="warthog_yellow")
    writer.fixed("base_link-warthog", "base_link", "warthog_base_link")


def _kinematics(tcp_distance, kinematics_path, camera_calibration_path=None):
    kinematics = load_yaml(kinematics_path)
    if camera_calibration_path:
        calibration = load_yaml(camera_calibration_path).get("camera_color_optical_frame_in_tool0")
        if not (isinstance(calibration, dict) and len(calibration.get("xyz", [])) == 3
                and len(calibration.get("rpy", [])) == 3):
            raise ValueError("%s: needs camera_color_optical_frame_in_tool0: "
                             "{xyz: [3 m], rpy: [3 rad]}" % camera_calibration_path)
        kinematics["camera_calibration"] = calibration
    if tcp_distance is not None:
        kinematics["tcp_distance"] = tcp_distance
    if not float(kinematics["tcp_distance"]) > 0.0:
        raise ValueError("tcp_distance must be > 0 m, got %r" % kinematics["tcp_distance"])
    return kinematics


def build_tool_urdf(tcp_distance=None, kinematics_path=KINEMATICS_YAML, camera_calibration=None):
    """The tool side alone, rooted at tool0: the camera and the shear (their frames are fixed).
    On a real robot it runs beside the driver's own description, which keeps the arm's factory
    calibration: a robot_state_publisher of this one publishes only the tool-side frames."""
    writer = UrdfWriter("pruning_tool")
    writer.link("tool0")
    _add_camera_and_shear(writer, _kinematics(tcp_distance, kinematics_path, camera_calibration))
    return writer.to_string()


def build_urdf(tcp_distance=None, kinematics_path=KINEMATICS_YAML, limits_path=JOINT_LIMITS_YAML,
               camera_calibration=None):
    """Returns the URDF text; tcp_distance overrides the YAML value when given, a camera
    calibration file (hand_eye_calibration's output) the nominal camera mount."""
    kinematics = _kinematics(tcp_distance, kinematics_path, camera_calibration)
    limits = load_yaml(limits_path)["joints"]
    missing = [joint for joint in ARM_JOINTS if joint not in limits]
    if missing:
        raise ValueError("%s lacks limits for %s" % (limits_path, ", ".join(missing)))
    writer = UrdfWriter("ur5e_pruning")
    _add_world_and_warthog(writer, kinematics)
    _add_arm(writer, kinematics, limits)
    _add_camera_and_shear(writer, kinematics)
    return writer.to_string()
