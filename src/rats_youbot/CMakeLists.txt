cmake_minimum_required(VERSION 3.10)
project(rats_youbot)

find_package(catkin REQUIRED)

catkin_python_setup()

catkin_package()

# Thin member mains; the logic is in src/rats_youbot (arm.py: ROS-free; member.py; ros_io.py).
catkin_install_python(PROGRAMS nodes/dummy nodes/rose nodes/base_guard nodes/signal_light
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
