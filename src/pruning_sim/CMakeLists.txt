cmake_minimum_required(VERSION 3.16)
project(pruning_sim)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(catkin REQUIRED COMPONENTS
  geometry_msgs
  pruning_description
  pruning_msgs
  roscpp
  rosgraph_msgs
  sensor_msgs
  std_msgs
  std_srvs
  trajectory_msgs
)
find_package(Bullet REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(EPOXY REQUIRED epoxy)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core
  CATKIN_DEPENDS geometry_msgs pruning_description pruning_msgs roscpp rosgraph_msgs sensor_msgs
    std_msgs std_srvs trajectory_msgs
  DEPENDS BULLET EIGEN3 orocos_kdl urdfdom
)

# pruning_description's headers (the arm's kinematics, the camera intrinsics, the parameter
# reader) come with catkin's.
include_directories(SYSTEM ${catkin_INCLUDE_DIRS})

# ROS-free core: orchard, meshes, EGL renderer, arm model, controller, contacts, simulator.
add_library(${PROJECT_NAME}_core
  src/arm_model.cpp
  src/camera_model.cpp
  src/collision_scene.cpp
  src/mesh.cpp
  src/orchard.cpp
  src/renderer.cpp
  src/sim_params.cpp
  src/simulator.cpp
  src/trajectory_executor.cpp
)
target_include_directories(${PROJECT_NAME}_core PUBLIC include)
# The core's headers need Eigen and pruning_description's; Bullet, urdfdom and epoxy stay private.
target_include_directories(${PROJECT_NAME}_core SYSTEM PUBLIC ${EIGEN3_INCLUDE_DIR})
target_include_directories(${PROJECT_NAME}_core SYSTEM PRIVATE
  ${BULLET_INCLUDE_DIRS} ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS} ${EPOXY_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_core PUBLIC ${pruning_description_LIBRARIES}
  PRIVATE ${BULLET_LIBRARIES} ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES} ${EPOXY_LIBRARIES})
target_compile_options(${PROJECT_NAME}_core PRIVATE -Wall -Wextra)

# The node: ROS wiring only.
add_executable(${PROJECT_NAME}_node src/msg_conversion.cpp src/pruning_sim_node.cpp src/sim_node.cpp)
add_dependencies(${PROJECT_NAME}_node ${catkin_EXPORTED_TARGETS})
target_link_libraries(${PROJECT_NAME}_node ${PROJECT_NAME}_core ${catkin_LIBRARIES})
target_compile_options(${PROJECT_NAME}_node PRIVATE -Wall -Wextra)

# Benchmark and frame dump (ROS-free), driven by scripts/benchmark_sim.
add_executable(${PROJECT_NAME}_benchmark src/benchmark_main.cpp)
target_link_libraries(${PROJECT_NAME}_benchmark ${PROJECT_NAME}_core)

catkin_install_python(PROGRAMS scripts/benchmark_sim scripts/peer_mujoco_benchmark.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(TARGETS ${PROJECT_NAME}_benchmark ${PROJECT_NAME}_core ${PROJECT_NAME}_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  catkin_add_gtest(${PROJECT_NAME}_core_test
    test/arm_test.cpp
    test/orchard_test.cpp
    test/renderer_test.cpp
    test/sim_params_test.cpp
    test/simulator_test.cpp
    test/trajectory_executor_test.cpp)
  target_compile_definitions(${PROJECT_NAME}_core_test PRIVATE
    PRUNING_URDF_PATH="${PROJECT_SOURCE_DIR}/../pruning_description/urdf/ur5e_pruning.urdf"
    PRUNING_SIM_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
    PRUNING_DESCRIPTION_CONFIG_DIR="${PROJECT_SOURCE_DIR}/../pruning_description/config")
  target_link_libraries(${PROJECT_NAME}_core_test ${PROJECT_NAME}_core gtest_main)
  add_rostest(test/sim_node.test)
endif()
