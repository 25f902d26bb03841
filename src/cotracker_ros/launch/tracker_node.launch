<launch>
  <arg name="config" default="$(find cotracker_ros)/config/tracker.yaml"
       doc="tracker_node parameter file"/>
  <arg name="profile" default=""
       doc="name of a YAML in config/profiles/ loaded over the config (only its keys change; the args below still win), e.g. support_depth; empty = none"/>
  <arg name="backend" default="" doc="auto | klt | cotracker3; empty: the file's value"/>
  <arg name="checkpoint" default=""
       doc="path of scaled_online.pth; empty: the file's value (klt when none, see the file)"/>
  <arg name="live" default=""
       doc="true: live mode for a real camera (queue 1, stale images skipped, docs/tracker.md); false: lockstep; empty: the file's value (false)"/>
  <arg name="follow_turns" default="" doc="klt: follow a turning camera (the servo's cut orientation; docs/tracker.md, 'A turning camera'); empty: the file's value (false)"/>
  <arg name="debug" default="false" doc="run the node under pdb"/>
  <arg name="respawn" default="false" doc="restart the node when it dies (else its death ends the launch)"/>
  <arg name="host" default=""
       doc="address of the machine that runs the node (a GPU host); empty: this machine. roslaunch starts it there over SSH (docs/network.md, 'The tracker on another machine')"/>
  <arg name="host_user" default="$(optenv USER root)" doc="SSH user on host"/>
  <arg name="host_ssh_port" default="22" doc="SSH port of host"/>
  <arg name="host_env_loader" default="$(find cotracker_ros)/scripts/remote_env.sh"
       doc="the env-loader on host: sets up the workspace there (the same path on both machines by default)"/>
  <arg name="launch_prefix" value="python3 -m pdb" if="$(arg debug)"/>
  <arg name="launch_prefix" value="" unless="$(arg debug)"/>

  <machine name="tracker_host" address="$(arg host)" user="$(arg host_user)"
           ssh-port="$(arg host_ssh_port)" env-loader="$(arg host_env_loader)" timeout="30"
           if="$(eval arg('host') != '')"/>
  <arg name="machine" value="$(eval 'tracker_host' if arg('host') else '')"/>
  <node pkg="cotracker_ros" type="tracker_node" name="tracker_node" output="screen" machine="$(arg machine)"
        respawn="$(arg respawn)" required="$(eval not respawn)" launch-prefix="$(arg launch_prefix)">
    <rosparam command="load" file="$(arg config)"/>
    <rosparam if="$(eval profile != '')" command="load"
              file="$(find cotracker_ros)/config/profiles/$(arg profile).yaml"/>
    <param name="backend" value="$(arg backend)" if="$(eval arg('backend') != '')"/>
    <param name="cotracker3/checkpoint" value="$(arg checkpoint)"
           if="$(eval arg('checkpoint') != '')"/>
    <param name="live" type="bool" value="$(arg live)" if="$(eval arg('live') != '')"/>
    <param name="klt/follow_turns" type="bool" value="$(arg follow_turns)"
           if="$(eval arg('follow_turns') != '')"/>
  </node>
</launch>
