<?xml version="1.0"?>
<package format="2">
  <name>brics_actuator</name>
  <version>0.7.0</version>
  <description>
    Message-only copy of the twelve BRICS actuator messages (JointPositions, JointVelocities,
    JointTorques, JointAccelerations, JointImpedances, JointConstraint, JointValue, Poison,
    CartesianPose, CartesianTwist, CartesianVector, CartesianWrench) used by
    youbot_driver_ros_interface and its clients.
    The definitions are wire-identical to the upstream package (same field order, types and
    names, hence the same md5sums), so a real youBot driver accepts what RATS publishes.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
</package>
