<?xml version="1.0"?>
<package format="3">
  <name>pruning_sim</name>
  <version>0.1.0</version>
  <description>Bullet-based orchard simulator: procedural tall-spindle orchard, kinematic UR5e, headless EGL RGB-D rendering of the D435, lockstep time and ground-truth pruning points.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>libepoxy-dev</build_depend>
  <build_depend>pkg-config</build_depend>
  <depend>bullet</depend>
  <depend>eigen</depend>
  <depend>geometry_msgs</depend>
  <depend>orocos_kdl</depend>
  <depend>pruning_description</depend>
  <depend>pruning_msgs</depend>
  <depend>roscpp</depend>
  <depend>rosgraph_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>trajectory_msgs</depend>
  <depend>urdfdom</depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>cv_bridge</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>roslib</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>rostest</test_depend>
</package>
