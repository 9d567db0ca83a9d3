"""rats_youbot — the youBot arm members Dummy and Rose (SPEC §5, §10).

Modules: ``arm`` (ROS-free: ArmWatcher, GripperWatcher, limit checks, brics messages),
``member`` (ArmMember and its actions), ``ros_io`` (driver topics, clock, tf), ``testing``
(FakeArm, FakeClock for unit tests).
"""
