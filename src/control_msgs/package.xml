<?xml version="1.0"?>
<package format="2">
  <name>control_msgs</name>
  <version>1.5.2</version>
  <description>
    Message-only copy of control_msgs 1.5 (the ROS 1 kinetic/noetic release), which Debian does
    not package: the actions FollowJointTrajectory, GripperCommand, JointTrajectory, PointHead,
    SingleJointPosition, the messages GripperCommand, JointControllerState, JointJog,
    JointTolerance, JointTrajectoryControllerState, PidState and the services
    QueryCalibrationState, QueryTrajectoryState. youbot_driver_ros_interface serves
    arm_1/arm_controller/follow_joint_trajectory with FollowJointTrajectory, and lab_sim does the same.
    The definitions are wire-identical to upstream's (same field order, types, names and constants,
    hence the same md5sums), so upstream's trajectory clients (MoveIt's controller interface,
    youbot_ros_simple_trajectory) build against this package and talk to a real driver or to lab_sim.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>actionlib_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <depend>trajectory_msgs</depend>
  <export>
    <architecture_independent/>
  </export>
</package>
