"""The mains of the members' nodes: each builds its ROS-free member with the ``start`` that wires
its ROS side once the node is up (nodes/dummy, nodes/rose: ``sys.exit(arm_member_main("rose"))``;
nodes/signal_light: ``sys.exit(signal_light_main())``)."""
from rats.ros_io.member_runtime import run_member

from rats_youbot.light import SignalLightMember
from rats_youbot.member import ArmMember
from rats_youbot.ros_io.arm import start_arm
from rats_youbot.ros_io.base import start_rose
from rats_youbot.ros_io.light import start_light
from rats_youbot.rose import RoseMember

# member id -> (member class, its start on ROS); nodes/dummy and nodes/rose share one main
ARM_MEMBERS = {"dummy": (ArmMember, start_arm), "rose": (RoseMember, start_rose)}


def arm_member_main(member_id, argv=None):
    """Run the arm member ``member_id`` (a key of :data:`ARM_MEMBERS`) as a node; returns the exit
    code of :func:`rats.ros_io.member_runtime.run_member`."""
    member_cls, start = ARM_MEMBERS[member_id]
    return run_member(lambda: member_cls(member_id, start=start), argv)


def signal_light_main(argv=None):
    """Run the member ``signal_light`` as a node; returns the exit code of :func:`rats.ros_io.member_runtime.run_member`."""
    return run_member(lambda: SignalLightMember("signal_light", start=start_light), argv)
