cmake_minimum_required(VERSION 3.10)
project(lab_sim)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)

catkin_python_setup()

add_service_files(FILES Reset.srv PlaceObject.srv InjectFault.srv)
generate_messages(DEPENDENCIES std_msgs)

# setup.bash puts the build's Python interpreter (the venv, with pybullet) first on PATH: the
# installed nodes start with `#!/usr/bin/env python3` (env-hooks/10.lab_sim_python.sh.in).
get_filename_component(LAB_SIM_PYTHON_BIN_DIR "${PYTHON_EXECUTABLE}" DIRECTORY)
catkin_add_env_hooks(10.lab_sim_python SHELLS sh DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/env-hooks)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)

catkin_install_python(PROGRAMS nodes/lab_sim
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY config launch rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
