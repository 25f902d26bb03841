<?xml version="1.0"?>
<package format="3">
  <name>pruning_integration_tests</name>
  <version>0.1.0</version>
  <description>Integration tests of the whole pruning pipeline (rostest files run by run_tests.sh). Not built by catkin: run_tests.sh puts this folder on ROS_PACKAGE_PATH so rostest can resolve its launch files.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>cotracker_ros</exec_depend>
  <exec_depend>pruning_eval</exec_depend>
  <exec_depend>pruning_sim</exec_depend>
  <exec_depend>pruning_visp_servo</exec_depend>
  <exec_depend>rostest</exec_depend>
</package>
