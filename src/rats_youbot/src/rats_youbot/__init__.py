"""rats_youbot — the youBot arm members Dummy and Rose (SPEC §5, §10).

Modules: ``arm`` (ROS-free: ArmWatcher, GripperWatcher, limit checks, brics messages),
``member`` (ArmMember and its actions), ``ros_io`` (driver topics, clock, tf), ``testing``
(FakeArm, FakeClock for unit tests).
"""

# The arm members' nodes (nodes/dummy, nodes/rose) share one main: member id -> (module, class).
ARM_MEMBERS = {"dummy": ("rats_youbot.member", "ArmMember"), "rose": ("rats_youbot.rose", "RoseMember")}


def arm_member_main(member_id, argv=None):
    """Run the arm member ``member_id`` (a key of :data:`ARM_MEMBERS`) as a node; returns the exit
    code of :func:`rats.ros_io.member_runtime.run_member` (a node does ``sys.exit(arm_member_main("rose"))``)."""
    import importlib

    from rats.ros_io.member_runtime import run_member
    module, cls = ARM_MEMBERS[member_id]
    member_cls = getattr(importlib.import_module(module), cls)
    return run_member(lambda: member_cls(member_id, ros=True), argv)
