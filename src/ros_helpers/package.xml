<?xml version="1.0"?>
<package format="2">
  <name>ros_helpers</name>
  <version>0.1.0</version>
  <description>
    The bottom floor's small shared helpers, free of any RATS notion, that the simulator, the
    framework and perception all use: transforms (quaternions, rpy, 4x4 matrices; scipy),
    typed ~parameter loading (params), the organized XYZRGB PointCloud2 layout and its
    packing (clouds), and the process and bounded-wait helpers of tests, tools and benches
    (processes).
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
</package>
