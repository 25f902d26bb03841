<?xml version="1.0"?>
<package format="3">
  <name>pruning_description</name>
  <version>0.1.0</version>
  <description>Plain URDF of the pruning robot (UR5e with ur_description frame names, RealSense D435 on the flange, pruning shear with pruner_tcp, Warthog base), its generator, the C++ arm kinematics, camera intrinsics type and parameter reader shared by the simulator and the servo, camera intrinsics and joint-limit configuration, and a launch file for robot_state_publisher.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>eigen</depend>
  <depend>kdl_parser</depend>
  <depend>orocos_kdl</depend>
  <depend>urdfdom</depend>
  <depend>xmlrpcpp</depend>
  <depend>yaml-cpp</depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>tf2_ros</test_depend>
</package>
