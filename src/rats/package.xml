<?xml version="1.0"?>
<package format="2">
  <name>rats</name>
  <version>0.1.0</version>
  <description>
    RATS framework (SPEC §4): actions, tasks, members, the global memory, the rats_core node
    (registry, task files, contract net) and the `rats` console.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>rospy</depend>
  <depend>actionlib</depend>
  <depend>actionlib_msgs</depend>
  <depend>rats_msgs</depend>
  <exec_depend>ros_helpers</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-jsonschema</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
</package>
