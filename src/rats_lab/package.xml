<?xml version="1.0"?>
<package format="2">
  <name>rats_lab</name>
  <version>0.1.0</version>
  <description>
    The RATS lab scenario: the tidy-up task file and its driver (what `make demo` runs and the
    system smoke test checks). It grows with the members: today it finds the object with Hawk.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rats</exec_depend>
  <exec_depend>rats_msgs</exec_depend>
  <exec_depend>lab_sim</exec_depend>
  <exec_depend>rats_perception</exec_depend>
  <exec_depend>rats_youbot</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>rats_ik</exec_depend>
  <exec_depend>ros_helpers</exec_depend>
  <exec_depend>youbot_lab_description</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosbag</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
