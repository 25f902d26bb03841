cmake_minimum_required(VERSION 3.16)
project(pruning_eval)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS nodes/trial_manager scripts/analyze_bags scripts/controller_figures scripts/replay_tracker scripts/robustness_table
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
