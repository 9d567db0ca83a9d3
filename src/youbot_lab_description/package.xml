<?xml version="1.0"?>
<package format="2">
  <name>youbot_lab_description</name>
  <version>0.1.0</version>
  <description>
    The physical description of the lab's youBots (Rose: base and arm; Dummy: the arm on its
    table), as ROS robots keep theirs in a *_description package: config/youbot_arm.yaml (joint
    origins, axes, the driver's limits, speed, finger travel), its checked loader
    (youbot_lab_description.geometry) and the plain-URDF generator (youbot_lab_description.urdf,
    `rosrun youbot_lab_description youbot_lab_urdf rose|dummy`) that robot_state_publisher, the
    simulator and rats_ik all read. Named apart from upstream's youbot_description so both can
    live in one workspace.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>ros_helpers</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pybullet-pip</test_depend>
  <test_depend>python3-pykdl</test_depend>
</package>
