<?xml version="1.0"?>
<package format="3">
  <name>pruning_eval</name>
  <version>0.1.0</version>
  <description>Evaluation of the pruning stack: trial manager for the 40-trial campaign, headless rosbag analysis, metrics, figures and reports.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
</package>
