cmake_minimum_required(VERSION 3.10)
project(rats_lab)

find_package(catkin REQUIRED)
catkin_python_setup()
catkin_package()

catkin_install_python(PROGRAMS nodes/tidy_up nodes/lab_markers nodes/calibrate_hawk nodes/calibrate_rose DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch tasks DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
