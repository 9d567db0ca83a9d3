"""lab_sim: the pybullet youBot lab behind a youbot_driver_ros_interface-compatible bridge."""
