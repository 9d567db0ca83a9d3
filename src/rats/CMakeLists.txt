cmake_minimum_required(VERSION 3.10)
project(rats)

find_package(catkin REQUIRED COMPONENTS rospy actionlib rats_msgs)

catkin_python_setup()

catkin_package(CATKIN_DEPENDS rospy actionlib rats_msgs)

# Nodes (thin mains) in the package's bin dir; the console `rats` on PATH (devel/bin).
catkin_install_python(PROGRAMS nodes/rats_core nodes/toy_member
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
catkin_install_python(PROGRAMS scripts/rats
  DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})

install(DIRECTORY config tasks launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
