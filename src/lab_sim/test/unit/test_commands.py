"""brics command checking as the real driver does it (YouBotOODLWrapper + youbot_driver): wrong
unit -> that entry dropped; out-of-range value -> that joint refused, the others apply; unknown
joint ignored; a duplicated joint keeps its first value; empty command warns; strict limits from
the encoder ticks; the gripper's inclusive bar range; the log throttle."""
import math

import pytest
from brics_actuator.msg import JointPositions, JointValue, JointVelocities

from lab_sim import commands
from youbot_lab_description import urdf
from lab_sim.world import load_config

GEO = urdf.load_geometry()
DRIVER = load_config()["driver"]
ARM = commands.driver_limits(DRIVER, vmax=GEO["velocity_limit"])
FINGERS = ("gripper_finger_joint_l", "gripper_finger_joint_r")
GRIP = commands.gripper_limits(DRIVER, FINGERS)


def positions(entries):
    return JointPositions(positions=[JointValue(joint_uri=n, unit=u, value=v) for n, u, v in entries])


def reasons(verdict):
    return [(r.joint, r.reason) for r in verdict.refusals]


def test_tick_limits_as_youbot_driver_computes_them():
    lo, hi = ARM.limits["arm_joint_1"]
    assert lo == pytest.approx(1000 / 4000 / 156 * 2 * math.pi, abs=1e-15) and 0.010069207 < lo < 0.0100693
    assert hi == pytest.approx(580000 / 4000 / 156 * 2 * math.pi, abs=1e-15)
    lo3, hi3 = ARM.limits["arm_joint_3"]      # not inverted: negative ticks, negative angles
    assert lo3 == pytest.approx(-320000 / 4000 / 100 * 2 * math.pi) and hi3 == pytest.approx(-math.pi / 200)
    assert commands.tick_limits(0.5, 100, [-50, 25], False) == pytest.approx((-math.pi / 2, math.pi / 4))
    assert commands.tick_limits([1, 2], 100, [-50, 25], True) == pytest.approx((-math.pi / 4, math.pi / 2))
    with pytest.raises(ValueError):
        commands.tick_limits(0, 4000, [-1, 1], False)


def test_geometry_limits_equal_the_driver_limits():
    """rats_ik's youbot_arm.yaml (RATS' own limit checks, the URDF) carries the driver's limits."""
    for j in GEO["joints"]:
        lo, hi = ARM.limits[j["name"]]
        assert j["lower"] == pytest.approx(lo, abs=1e-15) and j["upper"] == pytest.approx(hi, abs=1e-15), j["name"]


def test_rats_fold_and_candle_lie_strictly_inside():
    for pose in ("fold", "candle"):
        for name, v in zip([j["name"] for j in GEO["joints"]], GEO[pose]):
            assert ARM.inside(name, v), (pose, name, v, ARM.limits[name])


def test_full_candle_command_accepted():
    msg = positions([(j["name"], "rad", c) for j, c in zip(GEO["joints"], GEO["candle"])])
    v = commands.check_positions(msg, ARM, "rad")
    assert not v.refusals and len(v.accepted) == 5


def test_limits_are_strict_the_rounded_fold_value_is_refused():
    lo, hi = ARM.limits["arm_joint_1"]
    for value in (0.0100692, lo, hi, 0.0):
        v = commands.check_positions(positions([("arm_joint_1", "rad", value)]), ARM, "rad")
        assert v.accepted == {} and reasons(v) == [("arm_joint_1", commands.LIMIT)], value
    ok = commands.check_positions(positions([("arm_joint_1", "rad", 0.01006921)]), ARM, "rad")
    assert ok.accepted == {"arm_joint_1": 0.01006921} and not ok.refusals


def test_partial_command_accepted():
    v = commands.check_positions(positions([("arm_joint_3", "rad", -1.0)]), ARM, "rad")
    assert v.accepted == {"arm_joint_3": -1.0} and not v.refusals


def test_wrong_unit_dropped_others_applied():
    v = commands.check_positions(positions([("arm_joint_1", "deg", 90.0), ("arm_joint_2", "rad", 1.0)]),
                                 ARM, "rad")
    assert v.accepted == {"arm_joint_2": 1.0}
    assert reasons(v) == [("arm_joint_1", commands.UNIT)] and "unit" in v.refusals[0].message


@pytest.mark.parametrize("name,value", [("arm_joint_1", 0.0), ("arm_joint_1", 5.9), ("arm_joint_3", 0.0),
                                        ("arm_joint_2", float("nan")), ("arm_joint_4", -math.inf)])
def test_out_of_limit_refuses_that_joint_the_others_apply(name, value):
    msg = positions([("arm_joint_5", "rad", 1.0), (name, "rad", value)])
    v = commands.check_positions(msg, ARM, "rad")
    assert v.accepted == {"arm_joint_5": 1.0}
    assert reasons(v) == [(name, commands.LIMIT)] and name in v.refusals[0].message


def test_unknown_joint_ignored_others_apply():
    v = commands.check_positions(positions([("arm_joint_9", "rad", 1.0), ("arm_joint_2", "rad", 1.0)]),
                                 ARM, "rad")
    assert v.accepted == {"arm_joint_2": 1.0} and reasons(v) == [("arm_joint_9", commands.UNKNOWN_JOINT)]
    assert commands.UNKNOWN_JOINT not in commands.WARNED      # the driver says nothing about it


def test_duplicate_keeps_the_first_value():
    v = commands.check_positions(positions([("arm_joint_2", "rad", 1.0), ("arm_joint_2", "rad", 2.0)]), ARM, "rad")
    assert v.accepted == {"arm_joint_2": 1.0} and reasons(v) == [("arm_joint_2", commands.DUPLICATE)]
    # a first entry with the wrong unit never entered the driver's map: the second one counts
    v = commands.check_positions(positions([("arm_joint_2", "deg", 1.0), ("arm_joint_2", "rad", 2.0)]), ARM, "rad")
    assert v.accepted == {"arm_joint_2": 2.0}
    # a refused first value is not replaced by a later legal one
    v = commands.check_positions(positions([("arm_joint_2", "rad", 9.0), ("arm_joint_2", "rad", 2.0)]), ARM, "rad")
    assert v.accepted == {} and (("arm_joint_2", commands.LIMIT) in reasons(v))


def test_empty_command_warns():
    for check in (lambda: commands.check_positions(JointPositions(), ARM, "rad"),
                  lambda: commands.check_velocities(JointVelocities(), ARM),
                  lambda: commands.check_positions(JointPositions(), GRIP, "m")):
        v = check()
        assert v.accepted == {} and reasons(v) == [(None, commands.EMPTY)]
        assert commands.EMPTY in commands.WARNED


def test_gripper_same_rules_inclusive_range():
    ok = commands.check_positions(positions([("gripper_finger_joint_l", "m", 0.0115),
                                             ("gripper_finger_joint_r", "m", 0.0)]), GRIP, "m")
    assert not ok.refusals and ok.accepted == {"gripper_finger_joint_l": 0.0115, "gripper_finger_joint_r": 0.0}
    bad = commands.check_positions(positions([("gripper_finger_joint_l", "m", 0.02),
                                              ("gripper_finger_joint_r", "m", 0.005)]), GRIP, "m")
    assert bad.accepted == {"gripper_finger_joint_r": 0.005}
    assert reasons(bad) == [("gripper_finger_joint_l", commands.LIMIT)]
    unit = commands.check_positions(positions([("gripper_finger_joint_l", "mm", 5.0)]), GRIP, "m")
    assert unit.accepted == {} and reasons(unit) == [("gripper_finger_joint_l", commands.UNIT)]
    neg = commands.check_positions(positions([("gripper_finger_joint_r", "m", -1e-9)]), GRIP, "m")
    assert neg.accepted == {}


def test_velocities():
    msg = JointVelocities(velocities=[JointValue(joint_uri="arm_joint_1", unit="s^-1 rad", value=0.5),
                                      JointValue(joint_uri="arm_joint_2", unit="rad/s", value=0.5)])
    v = commands.check_velocities(msg, ARM)
    assert v.accepted == {"arm_joint_1": 0.5} and reasons(v) == [("arm_joint_2", commands.UNIT)]
    fast = JointVelocities(velocities=[JointValue(joint_uri="arm_joint_1", unit="s^-1 rad", value=-2.0),
                                       JointValue(joint_uri="arm_joint_3", unit="s^-1 rad", value=float("nan"))])
    v = commands.check_velocities(fast, ARM)
    assert v.accepted == {"arm_joint_1": pytest.approx(-math.pi / 2)}
    assert reasons(v) == [("arm_joint_1", commands.SATURATED), ("arm_joint_3", commands.LIMIT)]


def test_twist_clipped_and_non_finite_refused():
    t, note = commands.check_twist(1.5, 0.0, 0.0, 0.8, 1.5)
    assert t == (0.8, 0.0, 0.0) and "clipped" in note
    t, note = commands.check_twist(float("nan"), 0.0, 0.0, 0.8, 1.5)
    assert t is None and "refused" in note
    assert commands.check_twist(0.1, -0.2, 0.3, 0.8, 1.5) == ((0.1, -0.2, 0.3), None)


def test_throttle_one_line_per_key_and_period():
    now = [0.0]
    th = commands.Throttle(5.0, clock=lambda: now[0])
    assert th("a") == 0 and th("b") == 0
    emitted = []
    for _ in range(98):          # 20 Hz for 4.9 s: quiet
        now[0] += 0.05
        emitted.append(th("a"))
    assert emitted == [None] * 98
    now[0] += 0.2
    assert th("a") == 98         # the next line says how many it swallowed
    assert th("a") is None and th("b") == 0
