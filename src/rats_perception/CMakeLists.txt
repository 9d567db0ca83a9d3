cmake_minimum_required(VERSION 3.10)
project(rats_perception)

find_package(catkin REQUIRED)
# Only the PCL components the core uses (compile time: no io/visualization/VTK).
find_package(PCL 1.13 REQUIRED COMPONENTS common sample_consensus search kdtree segmentation features filters)
find_package(Eigen3 REQUIRED)

catkin_python_setup()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES rats_perception
)

# ROS-free C++ core: detection (floor plane, HSV, grid clusters, boxes) and 2-D line fitting.
add_library(rats_perception src/detection.cpp src/clustering.cpp src/line_fit.cpp)
target_include_directories(rats_perception PUBLIC include)
target_include_directories(rats_perception SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR})
target_compile_definitions(rats_perception PRIVATE ${PCL_DEFINITIONS})
target_compile_options(rats_perception PRIVATE -Wall -Wextra)
set_target_properties(rats_perception PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(rats_perception PRIVATE ${PCL_LIBRARIES})

include(rats_pybind11)
rats_add_pybind11_module(rats_perception_core bindings/rats_perception_py.cpp LINK_LIBRARIES rats_perception)
rats_add_gtest(rats_perception_gtest test/gtest/test_perception.cpp test/gtest/test_clustering.cpp
  LINK_LIBRARIES rats_perception)
if(TARGET rats_perception_gtest)
  # the clustering test compares with PCL's k-d tree EuclideanClusterExtraction
  target_include_directories(rats_perception_gtest SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIR})
  target_compile_definitions(rats_perception_gtest PRIVATE ${PCL_DEFINITIONS})
  target_link_libraries(rats_perception_gtest PRIVATE ${PCL_LIBRARIES})
endif()

catkin_install_python(PROGRAMS nodes/hawk nodes/eye
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(TARGETS rats_perception
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
