cmake_minimum_required(VERSION 3.10)
project(ros_helpers)

find_package(catkin REQUIRED)

catkin_python_setup()

catkin_package()

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) -> catkin run_tests
