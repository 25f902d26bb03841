<launch>
  <!-- Tracker + servo against a real UR5e and D435. Start the drivers first (not packaged in
       Debian 12; build them from source): ur_robot_driver (ur5e_bringup.launch, which publishes
       /joint_states and accepts /scaled_pos_joint_traj_controller/command) and
       realsense2_camera (rs_camera.launch align_depth:=true color_width:=640 color_height:=480).
       Their topic names are the ones the nodes use; no remapping is needed. -->
  <arg name="control_law" default="ibvs" doc="paper | ibvs"/>
  <arg name="tracker_backend" default="klt" doc="klt | cotracker3 | auto"/>
  <arg name="checkpoint" default="" doc="path of CoTracker3's scaled_online.pth"/>
  <arg name="description" default="true" doc="load robot_description and run robot_state_publisher (false if the driver's bringup already does)"/>

  <param name="/use_sim_time" value="false"/>
  <include if="$(arg description)" file="$(find pruning_description)/launch/load_description.launch"/>
  <include file="$(find cotracker_ros)/launch/tracker_node.launch">
    <arg name="backend" value="$(arg tracker_backend)"/>
    <arg name="checkpoint" value="$(arg checkpoint)"/>
  </include>
  <include file="$(find pruning_visp_servo)/launch/visp_servo.launch">
    <arg name="control_law" value="$(arg control_law)"/>
    <arg name="use_sim_time" value="false"/>
  </include>
</launch>
