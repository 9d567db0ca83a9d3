# nodes/rose: Rose's arm and base - her own ~params, default and unit (the declaration:
# rats_youbot.ros_io.base.BASE_IO_DEFAULTS, rats_youbot.drive_target.DRIVE_DEFAULTS
# (~drive_<key>), rats_youbot.base.BASE_DEFAULTS (~base/) and rats_youbot.localization.LOCALIZATION_DEFAULTS
# (~localization/) are read from this file), and her values of the ones every arm member shares
# (declared in arm_member.yaml, arm.yaml, pickup.yaml and rats' member_runtime.yaml). youbot.launch
# loads it, then config/rose_calibration.yaml over ~localization/ and its args (~localizer,
# ~pipeline, ~initial_pose, ...). Topic names are relative to the robot namespace /<robot>/.
# -- her values of the shared ones
robot: rose                   # (name) robot namespace: /rose/arm_1/..., /rose/cmd_vel, /rose/odom, /rose/scan
eye_id: eye                   # (member id) pickup measures the object with this member's find_obj_near
surface_frame: map            # (frame) place puts objects on the floor: map, z = surface_z (0 m)
heartbeat_period: 0.25        # s (wall): base_guard stops the base after 1 s without a heartbeat, so
                              # beat 4 times as often as the framework's 1 s that load jitter never trips it
# -- the base's ROS side (rats_youbot.ros_io.base)
map_file: ""                  # (path) lab map yaml; "" = rats_youbot/config/lab_map.yaml
map: {}                       # (map) the lab map inline (LabMap.from_dict); {} = none: map_file
localizer: fused              # (name) fused | thesis (rats_youbot.localization.make_localizer); its parameters are ~localization/<key>
initial_pose: []              # m, rad: [x, y, yaw] in map where odometry starts; [] = the map's rose/start
laser_offset: [0.28, 0.0, 0.0]  # m, rad: [x, y, yaw] of the laser on the base if tf has none
map_frame: ""                 # (frame) "" = the map's frame
odom_frame: ""                # (frame) "" = <robot>/odom
base_frame: ""                # (frame) "" = <robot>/base_footprint
tf_rate: 20.0                 # Hz of map -> odom on tf
pose_rate: 10.0               # Hz of ~pose
transform_tolerance: 0.1      # s the map -> odom stamp is post-dated (as amcl)
cmd_vel_topic: cmd_vel        # (topic) geometry_msgs/Twist (base frame)
odom_topic: odom              # (topic) nav_msgs/Odometry
scan_topic: scan              # (topic) sensor_msgs/LaserScan
# -- drive_to_object and pickup's base correction (rats_youbot.drive_target; ~drive_<key>)
drive_accept: 0.10            # m: a leg whose estimate ends this close to its target after move_base's max_moves is driven: the object stays well inside Eye's 50 x 60 cm field and the pickup measures it and corrects, as the thesis did after its single drive; with the thesis' localization (one laser correction per move, its 2 cm per-scan range bias, accepted within 5 cm of odometry) the moves ended 2.2, 2.5 and 5.7 cm off in 3 of 6 thesis-pipeline runs. Also pickup's base correction (RoseMember.base_accept)
drive_spot_radii: [0.0, 0.02, -0.02, 0.04, -0.04, 0.06]               # m, added to |pickup_spot| (nearest first)
drive_spot_angles_deg: [0.0, 15.0, -15.0, 30.0, -30.0, 45.0, -45.0]  # deg about the arm's z, from the spot's bearing
drive_object_margin: 0.01     # m kept between Rose's footprint (+ the map margin) and the object's box
base:                         # ~base/<key>: move_base (rats_youbot.base.BaseDriver)
  tolerance: 0.02             # m, default of move_base
  max_moves: 5                # (count) drive phases per move_base
  aim: 0.35                   # (fraction) correct again while farther than aim x tolerance (moves left), so that the estimate's own error still fits in the tolerance
  v_min: 0.01                 # m/s: the youBot base does not move slower (SPEC §2)
  v_max: 0.25                 # m/s per axis (the platform allows 0.8; slower slips less)
  gain: 0.8                   # m/s per m of remaining distance (1/s)
  axis_done: 0.002            # m: closed loop stops an axis this close to its target ...
  axis_restart: 0.006         # m: ... and drives it again when it is pushed this far off
  control_period: 0.05        # s (wall) between velocity commands
  settle_scans: 10            # (count) laser scans to wait for after a stop (each one has its own range bias: 10 average it down to a third)
  still_speed: 1.0e-4         # m/s: odometry twist below this counts as still
  settle_timeout: 5.0         # s (motion time) for the stop + scans, bounded by 3x + 5 s wall
  timeout_factor: 2.0         # (factor) a drive may take this x its planned time ...
  timeout_margin: 10.0        # s (motion time) ... + this
  wall_factor: 3.0            # (factor) wall-clock bound: wall_factor x timeout + wall_margin
  wall_margin: 10.0           # s (wall)
  stall_time: 4.0             # s (motion time) without 5 mm of progress while driving = blocked
  odom_timeout: 1.0           # s (wall, and of the motion clock) without odometry while driving = driver unreachable
  odom_wait: 5.0              # s (wall) a drive waits for fresh odometry before it starts
  clock_stall: 5.0            # s (wall) without the motion clock advancing = simulator dead
  footprint_margin: 0.03      # m around Rose's footprint kept clear of walls and obstacles
  path_step: 0.02             # m between footprint checks along the path
  accel: 0.0                  # m/s^2 per axis the commanded speed may change (0 = no limit); the open loop lengthens each axis' drive by v/a so its distance stays
  holding_v_max: 0.1          # m/s per axis while the gripper holds something (a gentle=True move): in lab_sim motion along the finger axis squeezes the fingers 3.3 mm at 0.1 m/s, 5.6 mm at 0.15, pushes the eraser out at 0.2 and drops it at 0.3
  holding_accel: 0.1          # m/s^2 per axis while holding: velocity changes ramp at most this fast
  # thesis=True (6.5): "Dieser [Geschwindigkeitsvektor] ergibt sich aus einer Fallunterscheidung anhand
  # der Distanz pro Dimension ... die Geschwindigkeit [soll] aufgrund der Genauigkeit gering gehalten
  # werden ..., aber auch nicht zu gering, da die minimale Geschwindigkeit der Plattform 0,01 Meter pro
  # Sekunde beträgt." The thesis gives no figures; these are the ones lab_sim's slip model was calibrated
  # at against table 4 (lab_sim.base.THESIS_SPEEDS; a rats_lab unit test keeps the two equal)
  thesis_speed_upto: [0.1, 0.5]     # m: an axis' distance up to each bound ...
  thesis_speeds: [0.05, 0.1, 0.12]  # m/s: ... takes this speed (the last one beyond)
localization:                 # ~localization/<key>: the estimator (rats_youbot.localization); youbot.launch loads config/rose_calibration.yaml over these (rats_lab calibrate_rose: the laser's measured noise, the start pose's σ = the operator's stated placement accuracy)
  # the filter
  init_sigma_xy: 0.03         # m, 1 σ of the start pose
  init_sigma_yaw_deg: 3.0     # deg, 1 σ of the start yaw
  odom_sigma_x: 0.10          # (ratio) relative error of an odometry step along base x
  odom_sigma_y: 0.40          # (ratio) ... along base y (the rollers slip: SPEC §9 up to 35 %)
  odom_sigma_yaw_per_m_deg: 2.0   # deg of yaw error per metre travelled
  odom_sigma_yaw_rel: 0.05    # (ratio) relative error of an odometry rotation
  odom_correlation: 0.5       # m: slip is systematic, not white: a step of d adds the variance (σ_rel)² · |d| · this, i.e. fully correlated over it
  odom_reset_jump: 0.2        # m: odometry jumping back to its origin by more = driver/lab reset
  history: 2.0                # s of odometry kept to match scans at their stamps
  mahalanobis_gate: 25.0      # (squared Mahalanobis distance) a wall measurement further off is an outlier
  reinflate_after: 10         # (count) scans with every wall rejected → covariance × 4 (re-acquire)
  # the laser's wall lines
  gate: 0.25                  # m across a wall piece (plus 3 σ of the estimate)
  end_margin: 0.10            # m kept clear of a piece's ends (recess edges, corners)
  max_incidence_deg: 65.0     # deg: rays more grazing than this are not used
  line_threshold: 0.02        # m, least band half-width of a wall's points (else 3 σ of the range noise)
  min_inliers: 12             # (count) points per wall piece
  range_sigma_rel: 0.01       # (ratio) laser σ per point, relative to the range
  bias_sigma_rel: 0.004       # (ratio) range-proportional error σ per wall piece
  scan_bias_sigma: 0.02       # m, σ of a range bias common to a whole scan (measured by calibrate_rose; the thesis' lab: "several cm", 7.3)
  sigma_floor: 0.003          # m, added to every wall distance
  angle_sigma_floor_deg: 0.3  # deg, added to every wall direction
  # the thesis' method (6.5): no parameter of its own - odometry only chooses the line
