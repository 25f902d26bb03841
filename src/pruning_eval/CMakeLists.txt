cmake_minimum_required(VERSION 3.16)
project(pruning_eval)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS scripts/analyze_bags
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
