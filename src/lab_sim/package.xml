<?xml version="1.0"?>
<package format="2">
  <name>lab_sim</name>
  <version>0.1.0</version>
  <description>
    The pybullet youBot lab: a world built from config/lab.yaml (room, walls with window recesses,
    Dummy's table, the wall camera, the object and distractors), the youBots from youbot_lab_description's URDF, and one bridge node that owns the physics and speaks the
    youbot_driver_ros_interface topics for /dummy and /rose, plus /clock, ground truth and
    reset/place services.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>brics_actuator</exec_depend>
  <exec_depend>control_msgs</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>ros_helpers</exec_depend>
  <exec_depend>youbot_lab_description</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-pybullet-pip</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>actionlib_msgs</test_depend>
  <test_depend>trajectory_msgs</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>rosservice</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
</package>
