cmake_minimum_required(VERSION 3.10)
project(control_msgs)

find_package(catkin REQUIRED COMPONENTS message_generation actionlib_msgs geometry_msgs std_msgs trajectory_msgs)

# all of upstream control_msgs 1.5 (kinetic/noetic), md5-identical (rats_msgs' unit test checks)
add_action_files(DIRECTORY action FILES
  FollowJointTrajectory.action
  GripperCommand.action
  JointTrajectory.action
  PointHead.action
  SingleJointPosition.action
)
add_message_files(DIRECTORY msg FILES
  GripperCommand.msg
  JointControllerState.msg
  JointJog.msg
  JointTolerance.msg
  JointTrajectoryControllerState.msg
  PidState.msg
)
add_service_files(DIRECTORY srv FILES
  QueryCalibrationState.srv
  QueryTrajectoryState.srv
)
generate_messages(DEPENDENCIES actionlib_msgs geometry_msgs std_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS message_runtime actionlib_msgs geometry_msgs std_msgs trajectory_msgs)
