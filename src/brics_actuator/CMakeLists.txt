cmake_minimum_required(VERSION 3.10)
project(brics_actuator)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs)

add_message_files(FILES
  Poison.msg
  JointValue.msg
  JointPositions.msg
  JointVelocities.msg
  JointTorques.msg
)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs)
