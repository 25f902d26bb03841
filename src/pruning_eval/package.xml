<?xml version="1.0"?>
<package format="3">
  <name>pruning_eval</name>
  <version>0.1.0</version>
  <description>Evaluation of the pruning stack: trial manager for the 40-trial campaign, headless rosbag analysis, metrics, figures and reports.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>cotracker_ros</exec_depend>
  <exec_depend>cv_bridge</exec_depend>
  <exec_depend>pruning_msgs</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>python3-imageio</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>geometry_msgs</test_depend>
  <test_depend>pruning_description</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>std_msgs</test_depend>
</package>
