cmake_minimum_required(VERSION 3.16)
project(pruning_visp_servo)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(catkin REQUIRED COMPONENTS
  geometry_msgs pruning_description pruning_msgs roscpp rosgraph_msgs sensor_msgs std_msgs std_srvs
  tf2_ros topic_tools trajectory_msgs)
find_package(Eigen3 REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(VISP REQUIRED COMPONENTS visp_core visp_vs visp_visual_features visp_robot visp_vision)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_calibration ${PROJECT_NAME}_control ${PROJECT_NAME}_ik
  CATKIN_DEPENDS geometry_msgs pruning_description pruning_msgs roscpp rosgraph_msgs sensor_msgs
    std_msgs std_srvs tf2_ros topic_tools trajectory_msgs
  DEPENDS EIGEN3 OpenCV VISP orocos_kdl urdfdom)

include_directories(include)
include_directories(SYSTEM ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR} ${orocos_kdl_INCLUDE_DIRS}
  ${urdfdom_INCLUDE_DIRS} ${VISP_INCLUDE_DIRS})

# ROS-free IK core on pruning_description's arm kinematics (the KDL chain from the URDF): the
# paper's iterative IK, the analytic UR IK.
add_library(${PROJECT_NAME}_ik
  src/fast_ik_solver.cpp
  src/paper_ik_solver.cpp
  src/ur_analytic_ik.cpp)
target_link_libraries(${PROJECT_NAME}_ik PUBLIC ${pruning_description_LIBRARIES}
  ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES})

# ROS-free control core: laws (paper, ViSP IBVS), robust depth, cut orientation, run state
# machine, controller.
add_library(${PROJECT_NAME}_control
  src/control_law.cpp
  src/control_law_registry.cpp
  src/cut_orientation.cpp
  src/joint_history.cpp
  src/joint_motion_limits.cpp
  src/robot_status.cpp
  src/robust_depth.cpp
  src/servo_controller.cpp
  src/servo_params.cpp
  src/servo_state_machine.cpp
  src/target_motion.cpp)
target_link_libraries(${PROJECT_NAME}_control PUBLIC ${PROJECT_NAME}_ik ${VISP_LIBRARIES})

# ROS-free hand-eye calibration of the flange camera: OpenCV chessboard, ViSP AX = XB.
add_library(${PROJECT_NAME}_calibration src/hand_eye_calibration.cpp)
target_include_directories(${PROJECT_NAME}_calibration SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_calibration PUBLIC ${pruning_description_LIBRARIES}
  ${VISP_LIBRARIES} ${OpenCV_LIBRARIES})

# The node: thin glue between ROS topics and the control core (its headers stay in src/:
# include/ is ROS-free).
add_executable(visp_servo_node
  src/msg_conversion.cpp
  src/servo_node.cpp
  src/visp_servo_node.cpp)
target_link_libraries(visp_servo_node ${PROJECT_NAME}_control ${catkin_LIBRARIES})
add_dependencies(visp_servo_node ${catkin_EXPORTED_TARGETS})

# The hand-eye calibration node: glue around the calibration core.
add_executable(hand_eye_calibration_node src/hand_eye_calibration_node.cpp src/msg_conversion.cpp)
target_link_libraries(hand_eye_calibration_node ${PROJECT_NAME}_calibration ${PROJECT_NAME}_control
  ${catkin_LIBRARIES})
add_dependencies(hand_eye_calibration_node ${catkin_EXPORTED_TARGETS})

# IK benchmark (the trac_ik protocol); run through scripts/benchmark_ik.
add_executable(${PROJECT_NAME}_benchmark_ik src/benchmark_ik.cpp)
target_link_libraries(${PROJECT_NAME}_benchmark_ik ${PROJECT_NAME}_ik)

install(TARGETS ${PROJECT_NAME}_calibration ${PROJECT_NAME}_control ${PROJECT_NAME}_ik
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS hand_eye_calibration_node ${PROJECT_NAME}_benchmark_ik visp_servo_node
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(PROGRAMS scripts/benchmark_ik DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  set(PRUNING_URDF_PATH
    "${CMAKE_CURRENT_SOURCE_DIR}/../pruning_description/urdf/ur5e_pruning.urdf")
  catkin_add_gtest(${PROJECT_NAME}_ik_test test/ik_test.cpp)
  target_compile_definitions(${PROJECT_NAME}_ik_test PRIVATE
    PRUNING_URDF_PATH="${PRUNING_URDF_PATH}")
  target_link_libraries(${PROJECT_NAME}_ik_test ${PROJECT_NAME}_ik gtest_main)

  catkin_add_gtest(${PROJECT_NAME}_control_test
    test/control_law_test.cpp test/cut_orientation_test.cpp test/joint_motion_limits_test.cpp
    test/robot_status_test.cpp
    test/robust_depth_test.cpp test/servo_controller_test.cpp
    test/servo_params_test.cpp test/target_motion_test.cpp)
  target_compile_definitions(${PROJECT_NAME}_control_test PRIVATE
    PRUNING_URDF_PATH="${PRUNING_URDF_PATH}" PRUNING_SERVO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  target_link_libraries(${PROJECT_NAME}_control_test ${PROJECT_NAME}_control gtest_main)

  catkin_add_gtest(${PROJECT_NAME}_msg_conversion_test
    src/msg_conversion.cpp test/msg_conversion_test.cpp)
  target_link_libraries(${PROJECT_NAME}_msg_conversion_test ${PROJECT_NAME}_control
    ${catkin_LIBRARIES} gtest_main)
  target_include_directories(${PROJECT_NAME}_msg_conversion_test PRIVATE src)
  add_dependencies(${PROJECT_NAME}_msg_conversion_test ${catkin_EXPORTED_TARGETS})

  # The calibration against the simulator's renderer and arm model (a rendered chessboard).
  find_package(pruning_sim REQUIRED)
  catkin_add_gtest(${PROJECT_NAME}_calibration_test test/hand_eye_calibration_test.cpp)
  target_compile_definitions(${PROJECT_NAME}_calibration_test PRIVATE
    PRUNING_URDF_PATH="${PRUNING_URDF_PATH}" PRUNING_SERVO_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")
  target_include_directories(${PROJECT_NAME}_calibration_test SYSTEM PRIVATE ${pruning_sim_INCLUDE_DIRS})
  target_link_libraries(${PROJECT_NAME}_calibration_test ${PROJECT_NAME}_calibration
    ${PROJECT_NAME}_ik ${pruning_sim_LIBRARIES} gtest_main)

  add_rostest(test/visp_servo_node.test)
  add_rostest(test/servo_sim_time.test)
endif()
