<?xml version="1.0"?>
<package format="3">
  <name>cotracker_ros</name>
  <version>0.1.0</version>
  <description>Point tracker node: CoTracker3 online (checkpoint-compatible, CPU and CUDA) and a classical pyramidal Lucas-Kanade backend, behind one tracker interface.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
</package>
