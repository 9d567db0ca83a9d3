# nodes/calibrate_rose: every ~param of Rose's laser calibration (rats_lab.ros_io.calibrate_rose);
# the declaration: rats_lab.ros_io.CALIBRATE_ROSE_DEFAULTS is read from this file.
scan_topic: /rose/scan        # (topic) sensor_msgs/LaserScan of the still Rose
odom_topic: /rose/odom        # (topic) nav_msgs/Odometry: the base must stand still throughout
scans: 200                    # (count) scans to collect (10 Hz: 20 s)
placement_sigma_xy: 0.03      # m, 1 sigma per axis: the operator's tape-measure accuracy when putting Rose on her start mark (stated, not measured)
placement_sigma_yaw_deg: 3.0  # deg, 1 sigma of her start yaw (stated)
max_jump: 0.05                # m: beams beside a larger range jump are left out
wall_timeout: 120.0           # s (wall) to collect the scans
output: ""                    # (path) the file to write; "" = rats_youbot/config/rose_calibration.yaml
note: ""                      # (text) how the run was made, into the file's calibration_info.how
