<launch>
  <!-- Loads robot_description and starts robot_state_publisher for the pruning robot. -->
  <arg name="tcp_distance" default="" doc="pruner_tcp distance in front of the colour optical centre [m]; empty = config/ur5e_kinematics.yaml (0.20 m), i.e. the committed urdf/ur5e_pruning.urdf"/>
  <arg name="publish_frequency" default="50.0" doc="robot_state_publisher rate [Hz]"/>

  <param if="$(eval tcp_distance == '')" name="robot_description"
         textfile="$(find pruning_description)/urdf/ur5e_pruning.urdf"/>
  <param unless="$(eval tcp_distance == '')" name="robot_description"
         command="$(find pruning_description)/scripts/generate_urdf --tcp-distance $(arg tcp_distance)"/>

  <node pkg="robot_state_publisher" type="robot_state_publisher" name="robot_state_publisher">
    <param name="publish_frequency" value="$(arg publish_frequency)"/>
  </node>
</launch>
