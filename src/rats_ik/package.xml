<?xml version="1.0"?>
<package format="2">
  <name>rats_ik</name>
  <version>0.1.0</version>
  <description>
    Closed-form kinematics of the KUKA youBot arm (SPEC §6, thesis 5.5): a ROS-free C++ core on
    Orocos KDL frames (FK, four-configuration IK with orientation projection, 5 mm linear motion,
    the Σ Δq² path graph), exposed to Python with pybind11 as rats_ik; the arm's numbers come from
    youbot_lab_description's config/youbot_arm.yaml, which the URDF reads too.
  </description>
  <maintainer email="rats@example.org">RATS developers</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>liborocos-kdl-dev</depend>
  <build_depend>eigen</build_depend>
  <build_depend>pybind11-dev</build_depend>
  <exec_depend>youbot_lab_description</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <test_depend>python3-pykdl</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
</package>
