<launch>
  <!-- The whole simulated pipeline: orchard simulator (+ robot_state_publisher), tracker, servo.
       Lockstep by default: results do not depend on the machine's speed (docs/architecture.md, "The lockstep handshake"). -->
  <arg name="control_law" default="ibvs" doc="paper | ibvs: the servo's control law"/>
  <arg name="align_before_approach" default="" doc="servo: centre the target before advancing (true; false: advance from the first cycle, as the paper's law does); empty = the servo config's (true) or its profile's"/>
  <arg name="scenario" default="" doc="simulator: a scenario of pruning_sim/config/scenarios/ loaded over its config, e.g. wind_1cm_05hz; empty = the still orchard"/>
  <arg name="servo_profile" default="" doc="servo: a profile of pruning_visp_servo/config/profiles/ loaded over its config, e.g. paper_reproduction (with control_law:=paper); empty = none"/>
  <arg name="tracker_backend" default="klt" doc="klt | cotracker3 | auto (cotracker3 when a checkpoint is found)"/>
  <arg name="tracker_follow_turns" default="$(eval 'true' if servo_profile == 'cut_orientation' else '')" doc="klt: follow a turning camera; default: true with servo_profile cut_orientation (the servo turns the camera), else the tracker config's (false)"/>
  <arg name="tracker_profile" default="" doc="tracker: a profile of cotracker_ros/config/profiles/ loaded over its config, e.g. support_depth; empty = none"/>
  <arg name="checkpoint" default="" doc="path of CoTracker3's scaled_online.pth (backend cotracker3/auto)"/>
  <arg name="seed" default="1" doc="orchard seed of the first world"/>
  <arg name="mode" default="lockstep" doc="lockstep | realtime"/>
  <arg name="lockstep_timeout" default="2.0" doc="bounded wall wait for the command answering a frame [s]"/>
  <arg name="respawn_tracker" default="false" doc="restart the tracker if it dies (the campaign sets it)"/>
  <arg name="tracker_host" default="" doc="run the tracker on this machine (address; a GPU host), the rest here; empty = all here (docs/network.md, 'The tracker on another machine')"/>
  <arg name="tracker_host_user" default="$(optenv USER root)" doc="SSH user on tracker_host"/>
  <arg name="camera_latency" default="" doc="simulator: camera capture to publish [s]; empty = pruning_sim.yaml's (0.066, a D435)"/>
  <arg name="speed_scaling" default="" doc="simulator: initial speed scaling factor [0, 1]; empty = pruning_sim.yaml's (1.0)"/>

  <include file="$(find pruning_sim)/launch/pruning_sim.launch">
    <arg name="mode" value="$(arg mode)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="lockstep_timeout" value="$(arg lockstep_timeout)"/>
    <arg name="camera_latency" value="$(arg camera_latency)"/>
    <arg name="speed_scaling" value="$(arg speed_scaling)"/>
    <arg name="scenario" value="$(arg scenario)"/>
  </include>
  <include file="$(find cotracker_ros)/launch/tracker_node.launch">
    <arg name="backend" value="$(arg tracker_backend)"/>
    <arg name="checkpoint" value="$(arg checkpoint)"/>
    <arg name="respawn" value="$(arg respawn_tracker)"/>
    <arg name="follow_turns" value="$(arg tracker_follow_turns)"/>
    <arg name="profile" value="$(arg tracker_profile)"/>
    <arg name="host" value="$(arg tracker_host)"/>
    <arg name="host_user" value="$(arg tracker_host_user)"/>
  </include>
  <include file="$(find pruning_visp_servo)/launch/visp_servo.launch">
    <arg name="control_law" value="$(arg control_law)"/>
    <arg name="align_before_approach" value="$(arg align_before_approach)"/>
    <arg name="profile" value="$(arg servo_profile)"/>
    <arg name="use_sim_time" value="true"/>
    <!-- In lockstep the simulator waits for every cycle: no wall-clock limit may change a result. -->
    <arg name="ik_timeout" value="$(eval '0.0' if mode == 'lockstep' else '')"/>
  </include>
</launch>
