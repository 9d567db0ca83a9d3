<?xml version="1.0"?>
<package format="2">
  <name>rats_msgs</name>
  <version>0.1.0</version>
  <description>
    RATS interfaces: the JSON-in-string action Rats.action, the core's registration and
    global-memory services, the bid (Cost) service, heartbeat and memory-change messages,
    the error-code table (Python + doc) and the JSON schema of the message envelope.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>actionlib_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>actionlib</exec_depend>
  <exec_depend>python3-jsonschema</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>brics_actuator</test_depend>
  <test_depend>control_msgs</test_depend>
  <test_depend>python3-pytest</test_depend>
</package>
