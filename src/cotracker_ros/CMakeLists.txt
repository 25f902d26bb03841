cmake_minimum_required(VERSION 3.16)
project(cotracker_ros)

find_package(catkin REQUIRED)
if(CATKIN_ENABLE_TESTING)
  find_package(catkin REQUIRED COMPONENTS rostest)
endif()
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS nodes/tracker_node scripts/benchmark_trackers
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The env-loader of a tracker on another machine (tracker_node.launch host:=); from an install
# space give it as host_env_loader:=<install>/lib/cotracker_ros/remote_env.sh.
install(PROGRAMS scripts/remote_env.sh DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # The Python unit tests (test/test_*.py) run under pytest from run_tests.sh.
  add_rostest(test/tracker_node_klt.test)
  add_rostest(test/tracker_node_bad_input.test)
  add_rostest(test/tracker_node_cotracker3.test)
endif()
