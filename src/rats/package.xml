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
  <exec_depend>rosgraph</exec_depend>
  <test_depend>rostest</test_depend>
</package>
