cmake_minimum_required(VERSION 3.10)
project(brics_actuator)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs)

# all twelve upstream messages (brics_actuator 0.7), md5-identical (rats_msgs' unit test checks)
add_message_files(FILES
  CartesianPose.msg
  CartesianTwist.msg
  CartesianVector.msg
  CartesianWrench.msg
  JointAccelerations.msg
  JointConstraint.msg
  JointImpedances.msg
  JointPositions.msg
  JointTorques.msg
  JointValue.msg
  JointVelocities.msg
  Poison.msg
)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs)
