cmake_minimum_required(VERSION 3.10)
project(rats_ik)

find_package(catkin REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(Eigen3 REQUIRED)

catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES rats_ik
  DEPENDS orocos_kdl
)

# ROS-free C++ core: closed-form FK/IK, linear paths, the path graph.
add_library(rats_ik src/youbot_kinematics.cpp)
target_include_directories(rats_ik PUBLIC include)
target_link_libraries(rats_ik PUBLIC ${orocos_kdl_LIBRARIES} Eigen3::Eigen)
target_compile_options(rats_ik PRIVATE -Wall -Wextra)
set_target_properties(rats_ik PROPERTIES POSITION_INDEPENDENT_CODE ON)

# rats_ik._core for Python (merges with src/rats_ik/*.py).
include(rats_pybind11)
rats_add_pybind11_module(rats_ik_core bindings/rats_ik_py.cpp LINK_LIBRARIES rats_ik)
# rats_ik._bench: the timing loops of bench/ik_bench.py, apart from the API.
rats_add_pybind11_module(rats_ik_bench bindings/rats_ik_bench_py.cpp LINK_LIBRARIES rats_ik MODULE_NAME _bench)

rats_add_gtest(rats_ik_gtest test/gtest/test_ik.cpp LINK_LIBRARIES rats_ik)

install(TARGETS rats_ik
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/rats_ik/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
