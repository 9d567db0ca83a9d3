cmake_minimum_required(VERSION 3.10)
project(youbot_lab_description)

find_package(catkin REQUIRED)

catkin_python_setup()

catkin_package()

# `rosrun youbot_lab_description youbot_lab_urdf rose|dummy` prints a robot's URDF (robot_description).
catkin_install_python(PROGRAMS scripts/youbot_lab_urdf
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) -> catkin run_tests
