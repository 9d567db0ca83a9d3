# youBot arm kinematics: THE geometry file. lab_sim generates the arm part of its URDF from it
# and rats_ik's YoubotArm() defaults equal it (a test checks both). SPEC §2, §6.
#
# Joint values are in the youbot_driver convention (fold = 0, as in joint_states and brics
# commands). Each joint is URDF-style: child = parent * Trans(xyz) * RPY(rpy) * Rot(axis, q).
# The rpy offsets are chosen so that q = candle gives the straight-up candle pose, i.e. the
# candle-zero angle is  theta = q - candle  (j2..j4, axis +y)  and  theta = candle - q  (j1, j5,
# axis -z: mirrored). Positive theta2..4 tilt the arm towards +x of arm_link_1.
#
# lower/upper: the real driver's limits, derived from the encoder ticks of youbot_driver's
# config/youbot-manipulator.cfg (ticks / ticks_per_round * gear_ratio * 2 pi; lab_sim's lab.yaml
# `driver` section holds the ticks, a lab_sim unit test keeps both equal). The driver refuses a
# setpoint ON a limit (strict: lower < q < upper), so RATS' own targets (fold, candle, holds) stay
# at least rats_ik.LIMIT_MARGIN inside.
#
# arm_link_0: on the j1 axis, z = 0 at the mounting surface, +x towards the A1 marking.
# tool (gripper tip): centre between the fingertip ends; z = approach (away from the wrist),
# y = finger travel. In candle the tool point is at (0.033, 0, 0.655) in arm_link_0.
base_frame: arm_link_0
tool_frame: arm_tool_link
velocity_limit: 1.5707963267948966    # rad/s, every joint
joints:
  - name: arm_joint_1
    parent: arm_link_0
    child: arm_link_1
    xyz: [0.0, 0.0, 0.0]
    rpy: [0.0, 0.0, 2.94961]
    axis: [0, 0, -1]
    lower: 0.010069207223044208
    upper: 5.84014018936564
    candle: 2.94961
  - name: arm_joint_2
    parent: arm_link_1
    child: arm_link_2
    xyz: [0.033, 0.0, 0.147]
    rpy: [0.0, -1.13446, 0.0]
    axis: [0, 1, 0]
    lower: 0.010069207223044208
    upper: 2.617993877991494
    candle: 1.13446
  - name: arm_joint_3
    parent: arm_link_2
    child: arm_link_3
    xyz: [0.0, 0.0, 0.155]
    rpy: [0.0, 2.54818, 0.0]
    axis: [0, 1, 0]
    lower: -5.026548245743669
    upper: -0.015707963267948967
    candle: -2.54818
  - name: arm_joint_4
    parent: arm_link_3
    child: arm_link_4
    xyz: [0.0, 0.0, 0.135]
    rpy: [0.0, -1.78896, 0.0]
    axis: [0, 1, 0]
    lower: 0.022123891926688684
    upper: 3.4292032486367465
    candle: 1.78896
  - name: arm_joint_5
    parent: arm_link_4
    child: arm_link_5
    xyz: [0.0, 0.0, 0.113]
    rpy: [0.0, 0.0, 2.92343]
    axis: [0, 0, -1]
    lower: 0.11061945963344343
    upper: 5.641592441305614
    candle: 2.92343
tool:
  parent: arm_link_5
  xyz: [0.0, 0.0, 0.105]     # j4 -> fingertip centre = 0.113 + 0.105 = 0.218 m
  rpy: [0.0, 0.0, 0.0]
gripper:
  joints: [gripper_finger_joint_l, gripper_finger_joint_r]
  travel: [0.0, 0.0115]      # m per finger; open = both at 0.0115 (~23 mm between fingers)
  axis: [0, 1, 0]            # finger travel along the tool y axis (l: +y, r: -y)
fold: [0.011, 0.011, -0.016, 0.023, 0.111]   # near all-zero, >= 2.9e-4 rad inside the strict limits
candle: [2.94961, 1.13446, -2.54818, 1.78896, 2.92343]
