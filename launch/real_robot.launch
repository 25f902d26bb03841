<launch>
  <!-- Tracker + servo against a real UR5e and D435, beside the drivers' own bring-ups (not
       packaged in Debian 12; build them from source). Start them first:
         roslaunch ur_robot_driver ur5e_bringup.launch robot_ip:=<ip>
             (publishes /joint_states, /robot_description with the robot's factory calibration,
              /speed_scaling_factor, /ur_hardware_interface/robot_program_running, and runs its
              own robot_state_publisher; accepts /scaled_pos_joint_traj_controller/command)
         roslaunch realsense2_camera rs_camera.launch align_depth:=true
             color_width:=640 color_height:=480 color_fps:=30
             depth_width:=640 depth_height:=480 depth_fps:=30
       Their topic names are the ones the nodes use; no remapping is needed.
       This file replaces nothing of theirs: /robot_description and /robot_state_publisher stay
       the driver's. It adds the tool-side frames (tool0 -> camera and shear, from
       pruning_description, a robot_state_publisher of its own under another name) and gives
       the servo its own copy of the full description for its IK chain. -->
  <arg name="control_law" default="ibvs" doc="paper | ibvs"/>
  <arg name="tracker_backend" default="klt" doc="klt | cotracker3 | auto"/>
  <arg name="servo_profile" default="" doc="servo: a profile of pruning_visp_servo/config/profiles/ loaded over its config, e.g. cut_orientation; empty = none"/>
  <arg name="tracker_follow_turns" default="$(eval 'true' if servo_profile == 'cut_orientation' else '')" doc="klt: follow a turning camera; default: true with servo_profile cut_orientation, else the tracker config's (false)"/>
  <arg name="tracker_profile" default="" doc="tracker: a profile of cotracker_ros/config/profiles/ loaded over its config, e.g. support_depth; empty = none"/>
  <arg name="checkpoint" default="" doc="path of CoTracker3's scaled_online.pth"/>
  <arg name="tracker_host" default="" doc="run the tracker on this machine (a GPU host) over SSH, the rest here (docs/network.md, 'The tracker on another machine'); empty = here"/>
  <arg name="tracker_host_user" default="$(optenv USER root)" doc="SSH user on tracker_host"/>
  <arg name="camera_calibration" default="" doc="the YAML hand_eye_calibration wrote (the camera's measured mount); empty = the nominal mount"/>

  <param name="/use_sim_time" value="false"/>
  <group ns="pruning">
    <param name="robot_description"
           command="$(find pruning_description)/scripts/generate_urdf --camera-calibration '$(arg camera_calibration)'"/>
    <param name="tool_description"
           command="$(find pruning_description)/scripts/generate_urdf --tool-only --camera-calibration '$(arg camera_calibration)'"/>
    <node pkg="robot_state_publisher" type="robot_state_publisher" name="tool_state_publisher">
      <remap from="robot_description" to="/pruning/tool_description"/>
    </node>
  </group>
  <include file="$(find cotracker_ros)/launch/tracker_node.launch">
    <arg name="backend" value="$(arg tracker_backend)"/>
    <arg name="checkpoint" value="$(arg checkpoint)"/>
    <!-- A real camera does not wait for the tracker: track the newest image (docs/tracker.md). -->
    <arg name="live" value="true"/>
    <arg name="follow_turns" value="$(arg tracker_follow_turns)"/>
    <arg name="profile" value="$(arg tracker_profile)"/>
    <arg name="host" value="$(arg tracker_host)"/>
    <arg name="host_user" value="$(arg tracker_host_user)"/>
  </include>
  <include file="$(find pruning_visp_servo)/launch/visp_servo.launch">
    <arg name="control_law" value="$(arg control_law)"/>
    <arg name="profile" value="$(arg servo_profile)"/>
    <arg name="use_sim_time" value="false"/>
    <arg name="description_param" value="/pruning/robot_description"/>
  </include>
</launch>
