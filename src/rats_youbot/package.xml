<?xml version="1.0"?>
<package format="2">
  <name>rats_youbot</name>
  <version>0.1.0</version>
  <description>
    The youBot arm members of RATS (SPEC §5, §10): Dummy (table arm) and Rose (the arm on the
    mobile base). A ROS-free arm/gripper control module (rats_youbot.arm: the joint_states
    watcher, limit checks, brics_actuator commands) and one generic arm member class.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rats</exec_depend>
  <exec_depend>rats_msgs</exec_depend>
  <exec_depend>rats_ik</exec_depend>
  <exec_depend>brics_actuator</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rats_perception</exec_depend>
  <exec_depend>ros_helpers</exec_depend>
  <exec_depend>youbot_lab_description</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>lab_sim</test_depend>
  <test_depend>std_srvs</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
