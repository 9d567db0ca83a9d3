# The default lab (SPEC §2 "suggested default lab"). Frame `map`: origin on the floor in the
# corner of the north (window) wall and the east wall, +x along the north wall, +y into the room,
# +z up. Units: metres, radians unless the key says _deg; colours rgba 0..1, HSV h in degrees
# 0..360, s and v 0..1 (SPEC §10 memory format).
physics:
  time_step: 0.004          # s; 250 Hz physics = the /clock rate
  gravity: -9.81
  solver_iterations: 50

room:
  size: [5.0, 4.0]          # x, y
  wall_height: 2.5
  wall_thickness: 0.2
  # radiator niches under the windows in the north wall (y = 0): 0.15 m deep, at laser height
  recesses:
    - {x: [1.0, 2.0], z: [0.10, 0.80], depth: 0.15}
    - {x: [3.0, 4.0], z: [0.10, 0.80], depth: 0.15}
  wall_rgba: [0.85, 0.85, 0.82, 1.0]
  floor_rgba: [0.45, 0.45, 0.47, 1.0]
  friction: 0.8

# Dummy's work table, near the south wall, outside the wall camera's floor view (y > 2.8)
table:
  center: [2.0, 3.55]       # x, y of the top's centre
  size: [0.8, 0.6]          # x, y
  height: 0.40              # top above the floor
  rgba: [0.55, 0.40, 0.25, 1.0]

robots:
  dummy:
    # arm_link_0 on the table top, facing into the room (-y)
    arm_base: {xyz: [2.0, 3.45, 0.40], yaw: -1.5707963267948966}
    start_joints: fold      # fold | candle | [q1..q5]
  rose:
    # base_footprint on the floor, facing the east wall (yaw = pi)
    base: {xyz: [1.6, 1.2, 0.0], yaw: 3.141592653589793}
    # a person puts Rose down on her start mark with a tape measure: the true start (at launch and
    # at every /lab_sim/reset) is the nominal pose above (or ~rose_x/y/yaw) plus a seeded error,
    # N(0, xy_sigma) per map axis and N(0, yaw_sigma_deg); with noise on only. RATS knows only the
    # nominal pose (its launch files pass that one).
    placement_error: {xy_sigma: 0.02, yaw_sigma_deg: 2.0}
    start_joints: fold
    max_speed: 0.8          # m/s per axis (youBot); faster cmd_vel entries are clipped
    max_yaw_rate: 1.5       # rad/s

# frames published by the bridge (node ~params override: ~map_frame, ~odom_frame, ~base_frame)
frames:
  map: map
  rose_odom: rose/odom
  rose_base: rose/base_footprint
  hawk: hawk_rgb_optical_frame

cameras:
  hawk:
    # the wall camera, looking into the room (+y), pitched down 62 deg about the global x axis.
    # xyz/rpy: pose of hawk_rgb_optical_frame in map (REP-103 optical: z forward, x right, y down);
    # rpy = (-(90 + 62) deg, 0, 0). Floor footprint ~ y 0.31 .. 2.77 m, ~5 m^2.
    xyz: [2.0, 0.1, 2.2]
    rpy: [-2.6529004630313806, 0.0, 0.0]
    pitch_deg: 62.0
    width: 640
    height: 480
    hfov_deg: 58.0
    near: 0.8
    far: 3.5
    near_clip: 0.3          # renderer near plane: depth steps +-0.3 mm at 3.5 m (EGL's 16-bit depth)
    rate_hz: 5.0
  eye:
    # the gripper XTion on Rose (frame rose/eye_rgb_optical_frame, from the URDF): in candle
    # ~0.86 m above the floor, tilted 12 deg from straight down towards base +x.
    frame: rose/eye_rgb_optical_frame
    width: 640
    height: 480
    hfov_deg: 58.0
    near: 0.8               # the XTion sees nothing nearer (SPEC §2): Rose's own plate is NaN
    far: 3.5
    # on Rose's mobile PC the thesis saw > 1 s delay and < 1 frame/s: a frame is captured every
    # 1 / rate_hz s of sim time and published latency_s later, stamped with its capture time
    rate_hz: 2.0
    latency_s: 0.5

laser:
  frame: rose/laser_link
  fov_deg: 240.0
  steps: 682                # 682 steps of 360/1024 deg
  angle_increment_deg: 0.3515625
  range_min: 0.02
  range_max: 4.0
  rate_hz: 10.0

# the object to tidy away: a pink rubber eraser
object:
  name: eraser
  size: [0.060, 0.018, 0.012]   # l, w, h
  mass: 0.020
  friction: 0.9
  rgba: [1.0, 0.35, 0.65, 1.0]
  hsv_min: [310.0, 0.45, 0.55]
  hsv_max: [350.0, 1.0, 1.0]
  # spawn: fixed pose (launch args object_x/object_y override x/y), or a seeded random pose in
  # `region` when mode is random (yaw uniform)
  spawn:
    mode: fixed
    xy: [1.0, 1.3]
    yaw: 0.3
    region: {x: [0.6, 3.4], y: [0.6, 2.4]}
  # /lab_sim/place_object_by_hand (a person putting the object on a marked spot, e.g. for the
  # Hawk's calibration): the pose asked for plus a seeded error, N(0, xy_sigma) per map axis and
  # N(0, yaw_sigma_deg), with noise on only; /lab_sim/place_object stays exact (test harnesses)
  hand_placement_error: {xy_sigma: 0.003, yaw_sigma_deg: 2.0}
  # where the tidy-up puts it away (map, m / rad; rats_lab's scenario driver writes it to the
  # memory as objects/<name>/target): a free spot on Dummy's table, 0.25 m from Dummy's arm base
  # (left of and behind it, away from the lamp), reached gripper-down both ways round
  target:
    xy: [1.8, 3.6]
    yaw: 0.5

# other boxes on the floor (not the object's colour); hsv = the rgba in HSV (h deg, s, v)
distractors:
  - {name: blue_block,   size: [0.05, 0.05, 0.05], mass: 0.05, xy: [2.6, 1.8], yaw: 0.5, rgba: [0.1, 0.25, 0.9, 1.0], hsv: [229, 0.89, 0.90]}
  - {name: green_block,  size: [0.08, 0.04, 0.03], mass: 0.05, xy: [3.2, 0.9], yaw: -0.4, rgba: [0.1, 0.75, 0.2, 1.0], hsv: [129, 0.87, 0.75]}
  - {name: yellow_block, size: [0.06, 0.02, 0.012], mass: 0.02, xy: [0.7, 2.2], yaw: 1.2, rgba: [0.95, 0.85, 0.1, 1.0], hsv: [53, 0.89, 0.95]}

# the youBot driver's own configuration (youbot_driver config/youbot-manipulator.cfg): the driver
# derives each joint's strict position limits from these encoder figures,
#   limit = ticks / encoder_ticks_per_round * gear_ratio * 2 pi   (negated and swapped when inverse)
# so j1 must be > 0.010069207 rad (the rounded 0.0100692 is refused). youbot_lab_description's youbot_arm.yaml
# carries the same limits (a lab_sim unit test keeps them equal).
driver:
  joints:
    arm_joint_1: {gear_ratio: [1, 156], encoder_ticks_per_round: 4000, limit_ticks: [-580000, -1000], inverse_direction: true}
    arm_joint_2: {gear_ratio: [1, 156], encoder_ticks_per_round: 4000, limit_ticks: [-260000, -1000], inverse_direction: true}
    arm_joint_3: {gear_ratio: [1, 100], encoder_ticks_per_round: 4000, limit_ticks: [-320000, -1000], inverse_direction: false}
    arm_joint_4: {gear_ratio: [1, 71], encoder_ticks_per_round: 4000, limit_ticks: [-155000, -1000], inverse_direction: true}
    arm_joint_5: {gear_ratio: [1, 71], encoder_ticks_per_round: 4000, limit_ticks: [-255000, -5000], inverse_direction: true}
  # [Joint_n] trajectory_controller_P/I/D/I_max/I_min (follow_joint_trajectory; lab_sim.trajectory)
  # and youbot-ethercat.cfg's EtherCATUpdateRate_[usec] (the controllers' cycle, s)
  trajectory_controller:
    default: {p: 20.0, i: 1.0, d: 0.0, i_max: 1000.0, i_min: -1000.0}
    arm_joint_4: {i: 10.0}
  ethercat_cycle_s: 0.001
  # GripperBar1/2: a bar position beyond [offset, offset + max travel] is refused (inclusive)
  gripper: {max_travel: 0.0115, bar_spacing_offset: 0.0}
  log_throttle: 5.0         # s (wall): one rosout line per robot, topic, joint and reason at most this often

arm:
  position_gain: 0.6
  holding_force: 30.0       # N m per joint with motors on
  off_friction: 0.05        # N m joint friction with motors off (the arm sags)
  # kg m^2: rotor inertia of a joint motor. With the motors off each joint carries it reflected
  # through its gear (driver.joints' gear_ratio: J = rotor x 156^2 .. 71^2, 0.024 .. 0.005 kg m^2),
  # far more than the wrist's own 5e-4: without it, joint 5 resting on the table or the floor spun
  # at pybullet's 100 rad/s cap, flipping 0.4 rad each step. An assumed lower bound for a brushless
  # motor of the joints' size (the youBot's documents give no rotor figure).
  off_rotor_inertia: 1.0e-6

gripper:
  finger_force: 10.0        # N per finger (pure friction grasp works at 2..20 N)
  finger_speed: 0.02        # m/s
  friction: 1.0
  # contact-gated assist: a fixed constraint palm->object, engaged only once both fingers are
  # stalled (closing, held short of their target) on opposite SIDE faces of the object for
  # assist_stall_s - never from a fingertip on the top face or on an edge (friction alone decides
  # then); released as soon as a finger opens or loses contact
  assist: true
  assist_max_force: 20.0    # N
  assist_side_deg: 25.0     # deg: contact normal within this of the finger's travel axis and of a side-face normal
  assist_min_force: 0.5     # N normal force per finger
  assist_stall_s: 0.05      # s both fingers stalled on the side faces before the assist engages

# noise (SPEC §9). `enabled` is the master switch (node ~noise / launch arg noise:=false).
noise:
  enabled: true
  base:
    # TRUE motion deviates from the command; odometry = commanded velocity x time (lab_sim.base;
    # calibrated against the thesis' table 4, config/thesis_table4.yaml, by bench/fidelity.py).
    # Per motion episode (standstill -> moving -> zero command), ranges [lo, hi] drawn uniformly.
    # start-up: the controller starts start_delay_s late, then the wheels spin for start_slip_s
    # moving the base at start_traction of the speed; speeding up is limited to accel (m/s^2),
    # the stop is abrupt (a slide of up to stop_slip_s x speed)
    start_delay_s: [0.05, 0.15]
    start_slip_s: [0.05, 0.25]
    start_traction: 0.5
    accel: 0.8
    stop_slip_s: 0.03
    # per-axis commands slower than min_speed (m/s) do not turn the wheels (odometry counts them)
    min_speed: 0.01
    # along base x the robot falls x_short short
    x_short: [0.03, 0.08]
    # along base y the true motion exceeds the command (odometry under-reports y) by
    #   y_gain = y_base + y_per_m * |commanded y travel so far in the episode| + y_per_mps * |v_y|
    # capped at y_max, times a per-episode factor drawn uniformly in y_scale; the sign of the
    # deviation is +1 (true > commanded)
    y_base: 0.2
    y_per_m: 0.1
    y_per_mps: 0.25
    y_max: 0.45
    y_scale: [0.8, 1.2]
    y_sign: 1.0
    # combined x+y moves: while both axes move, the x speed loses xy_x_slip of itself (the
    # rollers slip on the diagonal), gains xy_coupling (1/m) x the y travel so far (m) x |v_y|
    # and the y gain rises by xy_y_gain
    xy_x_slip: 0.05
    xy_coupling: 0.25
    xy_y_gain: 0.02
    # yaw drift per metre travelled, drawn per episode uniformly in [-yaw_per_m, yaw_per_m]
    yaw_per_m_deg: 0.8
  depth:
    # structured light (XTion / Kinect), both cameras (lab_sim.sensors.noise):
    # white axial noise sigma(z) = sigma_a + sigma_b * (z - z0)^2  (m) ...
    sigma_a: 0.0012
    sigma_b: 0.0019
    z0: 0.4
    # ... plus corr_rel * sigma(z) spatially correlated over corr_px-pixel cells
    corr_rel: 0.5
    corr_px: 16
    # disparity quantization: steps of disparity_step_px with the projector baseline (m):
    # depth steps z^2 * step / (f * baseline), 1.8 cm at 2.5 m
    baseline: 0.075
    disparity_step_px: 0.125
    # missing pixels: within edge_px of a depth jump > edge_jump (m), and the projector's shadow
    edge_jump: 0.05
    edge_px: 1
    shadow: true
  laser:
    sigma_rel: 0.01         # sigma = 1 % of the range
    clip_rel: 0.03          # clipped at 3 %
    bias: 0.0               # m, constant range bias
    scan_bias_sigma: 0.02   # m, a range bias drawn per scan, N(0, sigma) (the thesis: laser
                            # positions still off by several cm)
    # grazing walls read long: incidence_k * (1 / cos(incidence) - 1), at most incidence_max (m)
    incidence_k: 0.01
    incidence_max: 0.05
    # mixed pixels: a beam beside a range jump > mixed_jump (m) returns, with probability
    # mixed_prob, a range between the near and the far surface
    mixed_jump: 0.1
    mixed_prob: 0.5
  hawk_bias:
    # the wall camera's position-dependent bias, fixed by this file (not the seed): an
    # uncorrected lens distortion (OpenCV radial k1, k2 / tangential p1, p2, normalized image
    # coordinates) and an RGB/IR registration shift (normalized units = rad, 1 px = 0.0017) bend
    # each pixel's ray; a point at depth Z moves sideways by Z * delta, parallel to the floor.
    # On the floor: 3-16 cm, smooth, not separable; the thesis' per-direction linear factors
    # leave ~3 cm (its table 4: median 3.4 cm). lab_sim.sensors.noise documents both models
    # (model: polynomial = an offset field in map, origin/dx/dy/dz).
    model: lens
    k1: -0.10
    k2: 0.0
    p1: 0.014
    p2: -0.012
    shift: [0.022, 0.014]
    # the field drifts between the calibration and the runs (SPEC §9; the thesis calibrated once
    # and tested later): a seeded shift per lab seed, 1 sigma per map axis at the image centre
    # (noise.hawk_bias_drifted). Sized from the thesis' own spread: table 4's 24 gamma have the
    # mean (+1.09, +1.05) cm (standard error 0.57 / 0.53 cm per axis) - a common offset that a fit
    # to the calibration spots (zero mean residual there) does not leave, i.e. ~1 cm per axis of
    # drift between its calibration and its test series. Calibration and run each draw their
    # own drift, so their difference has sqrt(2) x this: 0.007 -> 1.0 cm per axis.
    drift_sigma: 0.007

# the signal light's lamp (lab_sim.lamp, driven by /signal_light/state): a visual-only column on
# Dummy's table, outside the wall camera's view of the floor; yellow blinks, green/red are steady
lamp:
  xyz: [2.3, 3.75, 0.40]    # m in map, centre of its foot on the table top
  radius: 0.03
  height: 0.20
  blink_period: 0.5         # s sim time, one on/off cycle
