<?xml version="1.0"?>
<package format="3">
  <name>pruning_msgs</name>
  <version>0.1.0</version>
  <description>Messages and services shared by the pruning visual-servoing stack: tracker queries and tracked points, servo state, trial results, simulator and servo services.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
