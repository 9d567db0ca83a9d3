# rosdep key -> how RATS installs it on Debian 12, checked in because rosdep's own database is
# not available offline (rosdep is not installed, and its sources live on github.com). The keys
# and package names follow rosdistro's rosdep/base.yaml and python.yaml (Debian bookworm entries).
#
# tools/manifests.py and tests/unit/test_manifests.py keep this file, every package.xml,
# setup/debian-packages.txt and setup/requirements.txt in agreement:
#   * every Python import and every launch-file package of a package is declared in its
#     package.xml (by the key below, or by the name of a workspace package);
#   * every key a package.xml uses is listed here, and its Debian packages are in
#     setup/debian-packages.txt (its pip packages in setup/requirements.txt);
#   * every line of setup/debian-packages.txt is reached from a key or listed under `tools`.

# Python modules whose import name is not their rosdep key (a ROS package imports by its own
# name: `import tf2_ros` -> key tf2_ros, those need no entry here).
python_modules:
  numpy: python3-numpy
  scipy: python3-scipy
  yaml: python3-yaml
  jsonschema: python3-jsonschema
  rospkg: python3-rospkg
  catkin_pkg: python3-catkin-pkg
  PyKDL: python3-pykdl
  pybullet: python3-pybullet-pip
  pytest: python3-pytest
  hypothesis: python3-hypothesis
  matplotlib: python3-matplotlib

# rosdep key -> Debian packages (in setup/debian-packages.txt).
debian:
  # build tools and message generation
  catkin: [catkin]
  message_generation: [ros-message-generation]
  message_runtime: [ros-message-runtime]
  genpy: [python3-genpy]
  # ROS client, tools, tests
  rospy: [python3-rospy]
  rosgraph: [python3-rosgraph]
  rosnode: [python3-rosnode]
  rosparam: [python3-rosparam]
  rosmsg: [python3-rosmsg]
  rostopic: [python3-rostopic]
  rosservice: [python3-rosservice]
  roslaunch: [python3-roslaunch]
  rosbag: [python3-rosbag]
  rostest: [python3-rostest, librostest-dev]
  rosunit: [python3-rosunit]
  actionlib: [python3-actionlib, libactionlib-dev]
  actionlib_msgs: [python3-actionlib-msgs, libactionlib-msgs-dev]
  std_msgs: [python3-std-msgs, libstd-msgs-dev]
  std_srvs: [python3-std-srvs, libstd-srvs-dev]
  sensor_msgs: [python3-sensor-msgs]
  nav_msgs: [python3-nav-msgs]
  geometry_msgs: [python3-geometry-msgs, libgeometry-msgs-dev]
  trajectory_msgs: [python3-trajectory-msgs, libtrajectory-msgs-dev]   # control_msgs' dependency
  rosgraph_msgs: [python3-rosgraph-msgs]
  tf2_msgs: [python3-tf2-msgs]
  tf2_ros: [python3-tf2-ros, libtf2-ros-dev]
  tf2_geometry_msgs: [python3-tf2-geometry-msgs]
  visualization_msgs: [python3-visualization-msgs]
  robot_state_publisher: [ros-robot-state-publisher]
  rviz: [rviz]
  # kinematics, perception, bindings
  liborocos-kdl-dev: [liborocos-kdl-dev]
  python3-pykdl: [python3-pykdl]
  kdl_parser: [libkdl-parser-dev]
  eigen: [libeigen3-dev]
  libpcl-all-dev: [libpcl-dev]
  pybind11-dev: [pybind11-dev, python3-pybind11]
  gtest: [libgtest-dev, googletest]
  # Python libraries from Debian
  python3-numpy: [python3-numpy]
  python3-matplotlib: [python3-matplotlib]
  python3-scipy: [python3-scipy]
  python3-yaml: [python3-yaml]
  python3-jsonschema: [python3-jsonschema]
  python3-rospkg: [python3-rospkg]
  python3-catkin-pkg: [python3-catkin-pkg]

# rosdep keys RATS installs with pip into the venv (setup/requirements.txt), not from Debian.
pip:
  python3-pybullet-pip: [pybullet]
  python3-pytest: [pytest]
  python3-hypothesis: [hypothesis]

# Debian packages the workspace needs that no package.xml names (the compiler, the venv,
# headless rendering, the ROS command-line tools a user runs by hand: rosnode, rostopic, ...).
tools:
  - build-essential
  - cmake
  - git
  - python3-dev
  - python3-venv
  - python3-pip
  - ros-core-dev
  - rosbash
  - python3-rosnode
  - python3-rosparam
  - python3-rosmsg
  - python3-rostopic
  - python3-roslaunch
  - python3-matplotlib
  - libegl1
  - libegl-mesa0
  - libgl1-mesa-dri
  - iproute2                 # ip netns/veth/bridge for the multi-host test
  - xvfb
  - clang-format             # the C++ style check (tests/unit/test_cpp_style.py)
