"""rats_youbot — the youBot arm members Dummy and Rose and the signal light (SPEC §5, §10).

Modules (ROS-free unless named the ROS side):

* ``arm`` — ArmWatcher, GripperWatcher, limit checks, brics messages: one arm motion, watched.
* ``arm_actions`` — the arm's actions: candle, fold, move_joints, move_to_pose, approach, gripper_open/close.
* ``handover_actions`` — the member side of the handover: arm_base, handover_prepare/approach/retreat.
* ``pickup`` — the arm members' tasks pickup and place.
* ``member`` — ArmMember: the arm actions, the handover actions and the tasks on one arm (Dummy).
* ``rose`` — RoseMember: ArmMember plus Rose's base actions move_base, loc, drive_to_object.
* ``base`` — BaseDriver: drive without rotating on the localization's estimate.
* ``base_map`` — LabMap: the lab's walls, recesses and obstacles as Rose knows them.
* ``base_guard`` — BaseGuard: stop the base when Rose's member falls silent while it moves.
* ``drive_target`` — where drive_to_object drives so that an object comes to the arm's pickup spot.
* ``localization`` — Rose's localizers (fused EKF, thesis) from odometry and laser wall lines.
* ``laser_calibration`` — Rose's laser noise from a still robot (rose_calibration.yaml).
* ``light`` — SignalLight and SignalLightMember: the traffic light that announces every motion.
* ``negotiation`` — the handover-point negotiation between the fixed and the mobile arm.
* ``handover`` — the core's handover step (give, take, rendezvous) and HANDOVER_DEFAULTS.
* ``handover_core`` — rats_core's ``~handover_module``: registers the step with its ROS side.
* ``ros_io`` — the ROS side (subpackage): driver topics, tf, ~params, the nodes' mains.
* ``testing``, ``base_testing`` — FakeArm, FakeClock, FakeBase and lab-test helpers (test helpers).
"""
