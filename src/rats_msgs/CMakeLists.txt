cmake_minimum_required(VERSION 3.10)
project(rats_msgs)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs actionlib_msgs)

catkin_python_setup()

add_message_files(FILES MemoryChange.msg Heartbeat.msg)
add_service_files(FILES
  Register.srv Unregister.srv
  MemoryGet.srv MemorySet.srv MemoryDelete.srv MemoryList.srv
  Cost.srv
)
add_action_files(FILES Rats.action)
generate_messages(DEPENDENCIES std_msgs actionlib_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs actionlib_msgs)

install(FILES doc/error_codes.md DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/doc)

catkin_install_python(PROGRAMS nodes/echo_server
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

include(rats_testing)
rats_add_package_tests()  # test/unit (pytest) and test/rostest/*.test -> catkin run_tests
