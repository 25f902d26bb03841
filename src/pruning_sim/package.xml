<?xml version="1.0"?>
<package format="3">
  <name>pruning_sim</name>
  <version>0.1.0</version>
  <description>Bullet-based orchard simulator: procedural tall-spindle orchard, kinematic UR5e, headless EGL RGB-D rendering of the D435, lockstep time and ground-truth pruning points.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
</package>
