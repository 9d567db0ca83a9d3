"""brics command validation like the real driver: wrong unit -> entry dropped (warning), value
beyond limits -> whole command refused (error), partial commands allowed."""
import math

import pytest
from brics_actuator.msg import JointPositions, JointValue, JointVelocities

from lab_sim import commands, urdf

GEO = urdf.load_geometry()
ARM = commands.JointLimits({j["name"]: (j["lower"], j["upper"]) for j in GEO["joints"]},
                           vmax=GEO["velocity_limit"])
GRIP = commands.JointLimits({"gripper_finger_joint_l": (0.0, 0.0115), "gripper_finger_joint_r": (0.0, 0.0115)})


def positions(entries):
    return JointPositions(positions=[JointValue(joint_uri=n, unit=u, value=v) for n, u, v in entries])


def test_full_candle_command_accepted():
    msg = positions([(j["name"], "rad", c) for j, c in zip(GEO["joints"], GEO["candle"])])
    v = commands.check_positions(msg, ARM, "rad")
    assert v.error is None and not v.warnings and len(v.accepted) == 5


def test_partial_command_accepted():
    v = commands.check_positions(positions([("arm_joint_3", "rad", -1.0)]), ARM, "rad")
    assert v.accepted == {"arm_joint_3": -1.0} and v.error is None


def test_wrong_unit_dropped_others_applied():
    v = commands.check_positions(positions([("arm_joint_1", "deg", 90.0), ("arm_joint_2", "rad", 1.0)]),
                                 ARM, "rad")
    assert v.accepted == {"arm_joint_2": 1.0}
    assert len(v.warnings) == 1 and "unit" in v.warnings[0] and v.error is None


@pytest.mark.parametrize("name,value", [("arm_joint_1", 0.0), ("arm_joint_1", 5.9), ("arm_joint_3", 0.0),
                                        ("arm_joint_2", float("nan")), ("arm_joint_4", -math.inf)])
def test_out_of_limit_refuses_whole_command(name, value):
    msg = positions([("arm_joint_5", "rad", 1.0), (name, "rad", value)])
    v = commands.check_positions(msg, ARM, "rad")
    assert v.accepted == {} and v.error and name in v.error


def test_unknown_joint_refused():
    v = commands.check_positions(positions([("arm_joint_9", "rad", 1.0)]), ARM, "rad")
    assert v.accepted == {} and "unknown joint_uri" in v.error


def test_gripper_limits_and_unit():
    ok = commands.check_positions(positions([("gripper_finger_joint_l", "m", 0.0115),
                                             ("gripper_finger_joint_r", "m", 0.0)]), GRIP, "m")
    assert ok.error is None and len(ok.accepted) == 2
    bad = commands.check_positions(positions([("gripper_finger_joint_l", "m", 0.02)]), GRIP, "m")
    assert bad.accepted == {} and bad.error
    unit = commands.check_positions(positions([("gripper_finger_joint_l", "mm", 5.0)]), GRIP, "m")
    assert unit.accepted == {} and unit.warnings and unit.error is None


def test_velocities():
    msg = JointVelocities(velocities=[JointValue(joint_uri="arm_joint_1", unit="s^-1 rad", value=0.5),
                                      JointValue(joint_uri="arm_joint_2", unit="rad/s", value=0.5)])
    v = commands.check_velocities(msg, ARM)
    assert v.accepted == {"arm_joint_1": 0.5} and len(v.warnings) == 1
    fast = JointVelocities(velocities=[JointValue(joint_uri="arm_joint_1", unit="s^-1 rad", value=2.0)])
    assert commands.check_velocities(fast, ARM).error


def test_twist_clipped_and_non_finite_refused():
    t, note = commands.check_twist(1.5, 0.0, 0.0, 0.8, 1.5)
    assert t == (0.8, 0.0, 0.0) and "clipped" in note
    t, note = commands.check_twist(float("nan"), 0.0, 0.0, 0.8, 1.5)
    assert t is None and "refused" in note
    assert commands.check_twist(0.1, -0.2, 0.3, 0.8, 1.5) == ((0.1, -0.2, 0.3), None)
