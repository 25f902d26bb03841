<?xml version="1.0"?>
<!-- The visual servo node (pruning_visp_servo). Needs robot_description, /joint_states,
     the aligned depth + camera_info and /tracker/points. -->
<launch>
  <arg name="config" default="$(find pruning_visp_servo)/config/visp_servo.yaml"
       doc="YAML with every parameter of the node"/>
  <arg name="control_law" default="paper" doc="paper | ibvs (overrides the YAML)"/>
  <arg name="align_before_approach" default="" doc="centre the target before advancing (true; false: advance from the first cycle, as the paper's law does); empty = the servo config's (true) or its profile's"/>
  <arg name="profile" default=""
       doc="name of a YAML in config/profiles/ loaded over the config (only its keys change; the args above still win), e.g. paper_reproduction; empty = none"/>
  <arg name="load_description" default="false"
       doc="load pruning_description's URDF into robot_description"/>
  <arg name="use_sim_time" default="false" doc="follow /clock (the simulator)"/>
  <arg name="ik_timeout" default="" doc="wall-clock watchdog of one IK solve [s], 0 = none (a lockstep simulation); empty = the config's"/>
  <arg name="description_param" default="robot_description"
       doc="the parameter holding the URDF of the IK chain base_link -> camera (a real robot: a copy of its own, beside the driver's robot_description)"/>
  <arg name="debug" default="false" doc="run the node in gdb"/>
  <arg unless="$(arg debug)" name="launch_prefix" value=""/>
  <arg if="$(arg debug)" name="launch_prefix" value="gdb -ex run --args"/>

  <param name="use_sim_time" value="$(arg use_sim_time)"/>
  <param if="$(arg load_description)" name="robot_description"
         textfile="$(find pruning_description)/urdf/ur5e_pruning.urdf"/>

  <node pkg="pruning_visp_servo" type="visp_servo_node" name="visp_servo" output="screen"
        launch-prefix="$(arg launch_prefix)">
    <remap from="robot_description" to="$(arg description_param)"/>
    <rosparam command="load" file="$(arg config)"/>
    <param name="control_law" value="$(arg control_law)"/>
    <param if="$(eval align_before_approach != '')" name="align_before_approach"
           value="$(arg align_before_approach)"/>
    <rosparam if="$(eval profile != '')" command="load"
              file="$(find pruning_visp_servo)/config/profiles/$(arg profile).yaml"/>
    <param if="$(eval ik_timeout != '')" name="ik/timeout" value="$(arg ik_timeout)"/>
  </node>
</launch>
