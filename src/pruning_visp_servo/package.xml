<?xml version="1.0"?>
<package format="3">
  <name>pruning_visp_servo</name>
  <version>0.1.0</version>
  <description>Visual servoing toward a tracked pruning point: the paper's iterative IK on KDL, the paper's proportional law and ViSP IBVS, depth-based stop, safety state machine, and the servo node.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
</package>
