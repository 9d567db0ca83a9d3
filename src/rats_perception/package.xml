<?xml version="1.0"?>
<package format="2">
  <name>rats_perception</name>
  <version>0.1.0</version>
  <description>
    RATS perception (SPEC §7): a ROS-free C++ core on PCL (floor removal, HSV filter, Euclidean
    clusters, oriented boxes; RANSAC 2-D lines for the laser), its pybind11 module
    rats_perception._core, and the camera members Hawk (find_obj) and Eye (find_obj_near).
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>libpcl-all-dev</build_depend>
  <build_depend>eigen</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rats</exec_depend>
  <exec_depend>rats_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>tf2_ros</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>ros_helpers</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>lab_sim</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
</package>
