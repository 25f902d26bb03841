<launch>
  <!-- The Bullet orchard simulator with robot_state_publisher (tf of the robot). -->
  <arg name="mode" default="lockstep" doc="lockstep | realtime"/>
  <arg name="seed" default="1" doc="orchard seed"/>
  <arg name="lockstep_timeout" default="1.0" doc="bounded wall wait for the command answering a frame [s]"/>
  <arg name="camera_latency" default="" doc="capture to publish [s]; empty = the config's"/>
  <arg name="speed_scaling" default="" doc="initial speed scaling factor [0, 1]; empty = the config's"/>
  <arg name="calibration_board" default="false" doc="render the chessboard of the config's calibration_board (hand-eye calibration)"/>
  <arg name="config" default="$(find pruning_sim)/config/pruning_sim.yaml" doc="simulator parameters"/>
  <arg name="scenario" default="" doc="name of a YAML in config/scenarios/ loaded over the config (only its keys change), e.g. wind_1cm_05hz; empty = the still orchard"/>
  <arg name="description" default="true" doc="also load robot_description and start robot_state_publisher"/>
  <arg name="debug" default="false" doc="run the node under gdb"/>
  <arg unless="$(arg debug)" name="launch_prefix" value=""/>
  <arg if="$(arg debug)" name="launch_prefix" value="gdb -ex run --args"/>

  <param name="/use_sim_time" value="true"/>
  <!-- robot_state_publisher throttles /tf by the clock: at its default 50 Hz a lagging /clock
       made it skip some of the 30 Hz frames' transforms; one /tf per joint state is wanted. -->
  <include if="$(arg description)" file="$(find pruning_description)/launch/load_description.launch">
    <arg name="publish_frequency" value="10000.0"/>
  </include>
  <param unless="$(arg description)" name="robot_description"
         textfile="$(find pruning_description)/urdf/ur5e_pruning.urdf"/>

  <node pkg="pruning_sim" type="pruning_sim_node" name="pruning_sim" output="screen" required="true"
        launch-prefix="$(arg launch_prefix)">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval scenario != '')" command="load"
              file="$(find pruning_sim)/config/scenarios/$(arg scenario).yaml"/>
    <rosparam command="load" ns="camera" file="$(find pruning_description)/config/d435_640x480.yaml"/>
    <rosparam command="load" ns="joint_limits" file="$(find pruning_description)/config/ur5e_joint_limits.yaml"/>
    <param name="mode" value="$(arg mode)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
    <param if="$(eval str(arg('camera_latency')) != '')" name="camera_latency" value="$(arg camera_latency)"/>
    <param if="$(eval str(arg('speed_scaling')) != '')" name="controller/speed_scaling" value="$(arg speed_scaling)"/>
    <rosparam if="$(arg calibration_board)" param="calibration_board/enabled">true</rosparam>
  </node>
</launch>
