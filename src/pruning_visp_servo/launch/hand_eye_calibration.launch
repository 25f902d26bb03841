<launch>
  <!-- Hand-eye calibration of the flange camera with a chessboard, beside ur_robot_driver and
       realsense2_camera (see docs/hand_eye_calibration.md): jog the arm to a view, call
       /hand_eye_calibration/capture; after min_views views call /hand_eye_calibration/solve. -->
  <arg name="output" default="$(env HOME)/camera_calibration.yaml" doc="the YAML ~solve writes (absolute path)"/>
  <arg name="config" default="$(find pruning_visp_servo)/config/hand_eye_calibration.yaml" doc="node parameters"/>
  <node pkg="pruning_visp_servo" type="hand_eye_calibration_node" name="hand_eye_calibration" output="screen">
    <rosparam command="load" file="$(arg config)"/>
    <param name="output" value="$(arg output)"/>
  </node>
</launch>
