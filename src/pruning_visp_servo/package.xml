<?xml version="1.0"?>
<package format="3">
  <name>pruning_visp_servo</name>
  <version>0.1.0</version>
  <description>Visual servoing toward a tracked pruning point: the paper's iterative IK on KDL, the paper's proportional law and ViSP IBVS, depth-based stop, safety state machine, and the servo node.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>eigen</depend>
  <depend>geometry_msgs</depend>
  <depend>libopencv-dev</depend>
  <depend>orocos_kdl</depend>
  <depend>pruning_description</depend>
  <depend>pruning_msgs</depend>
  <depend>roscpp</depend>
  <depend>rosgraph_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>tf2_ros</depend>
  <depend>topic_tools</depend>
  <depend>trajectory_msgs</depend>
  <depend>urdfdom</depend>
  <depend>visp</depend>
  <test_depend>cv_bridge</test_depend>
  <test_depend>genpy</test_depend>
  <test_depend>pruning_sim</test_depend>
  <test_depend>python3-numpy</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>roslib</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
</package>
