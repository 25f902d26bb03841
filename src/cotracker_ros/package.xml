<?xml version="1.0"?>
<package format="3">
  <name>cotracker_ros</name>
  <version>0.1.0</version>
  <description>Point tracker node: CoTracker3 online (checkpoint-compatible, CPU and CUDA) and a classical pyramidal Lucas-Kanade backend, behind one tracker interface. The CoTracker3 model code (src/point_tracking/cotracker3*.py) is CC BY-NC 4.0 like the published model.</description>
  <maintainer email="dev@pruning-stack.example">Pruning stack developers</maintainer>
  <license>BSD-3-Clause</license>
  <license>CC-BY-NC-4.0</license>

  <buildtool_depend>catkin</buildtool_depend>
  <buildtool_depend condition="$ROS_PYTHON_VERSION == 3">python3-setuptools</buildtool_depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>cv_bridge</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>pruning_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>
  <exec_depend>python3-torch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
