<launch>
  <arg name="config" default="$(find cotracker_ros)/config/tracker.yaml"
       doc="tracker_node parameter file"/>
  <arg name="backend" default="" doc="auto | klt | cotracker3; empty: the file's value"/>
  <arg name="checkpoint" default=""
       doc="path of scaled_online.pth; empty: the file's value (klt when none, see the file)"/>
  <arg name="live" default=""
       doc="true: live mode for a real camera (queue 1, stale images skipped, docs/tracker.md); false: lockstep; empty: the file's value (false)"/>
  <arg name="debug" default="false" doc="run the node under pdb"/>
  <arg name="respawn" default="false" doc="restart the node when it dies (else its death ends the launch)"/>
  <arg name="launch_prefix" value="python3 -m pdb" if="$(arg debug)"/>
  <arg name="launch_prefix" value="" unless="$(arg debug)"/>

  <node pkg="cotracker_ros" type="tracker_node" name="tracker_node" output="screen"
        respawn="$(arg respawn)" required="$(eval not respawn)" launch-prefix="$(arg launch_prefix)">
    <rosparam command="load" file="$(arg config)"/>
    <param name="backend" value="$(arg backend)" if="$(eval arg('backend') != '')"/>
    <param name="cotracker3/checkpoint" value="$(arg checkpoint)"
           if="$(eval arg('checkpoint') != '')"/>
    <param name="live" type="bool" value="$(arg live)" if="$(eval arg('live') != '')"/>
  </node>
</launch>
