cmake_minimum_required(VERSION 3.10)
project(rats_youbot)

find_package(catkin REQUIRED)

catkin_python_setup()

catkin_package()

# Thin member mains (rats_youbot.ros_io.nodes); the logic is in src/rats_youbot, ROS-free but for ros_io/.
catkin_install_python(PROGRAMS nodes/dummy nodes/rose nodes/base_guard nodes/signal_light
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
