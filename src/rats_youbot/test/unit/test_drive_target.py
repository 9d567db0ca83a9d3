"""Where Rose drives to pick an object up (rats_youbot.drive_target) and her drive_to_object
action on the fake base (no ROS)."""
import math
import os

import numpy as np
import pytest

import rats_ik
from rats import RatsError
from rats.testing import FakeContext
from rats_msgs.error_codes import ErrorCode
from rats_youbot import drive_target as D
from rats_youbot import base_testing
from rats_youbot.base_map import LabMap, rectangle

MAP = os.path.join(os.path.dirname(__file__), "..", "..", "config", "lab_map.yaml")
ARM_IN_BASE = rats_ik.pose(0.143, 0.0, 0.15, 0.0, 0.0, 0.0)   # arm_link_0 on Rose's plate, ahead of the centre
SPOT = (0.25, 0.0)
SIZE = [0.06, 0.018, 0.012]


@pytest.fixture(scope="module")
def lab_map():
    return LabMap.load(MAP)


def arm_in_map(x, y, yaw):
    return rats_ik.pose(x, y, 0.0, 0.0, 0.0, yaw) @ ARM_IN_BASE


def object_in_arm(plan_target, yaw, obj):
    T = arm_in_map(plan_target[0], plan_target[1], yaw)
    return (np.linalg.inv(T) @ [obj[0], obj[1], 0.15, 1.0])[:2]


@pytest.mark.parametrize("yaw", [math.pi, 0.0, 0.5, -2.0])
def test_base_target_puts_the_object_at_the_spot(yaw):
    t = D.base_target((1.6, 1.2), arm_in_map(1.6, 1.2, yaw), (1.0, 1.5), SPOT)
    assert object_in_arm(t, yaw, (1.0, 1.5)) == pytest.approx(SPOT, abs=1e-9)


@pytest.mark.parametrize("obj", [(1.0, 1.3), (1.2, 2.2), (0.7, 0.7), (3.3, 2.3), (2.5, 1.5), (2.1, 1.2), (1.6, 1.9)])
def test_plan_is_clear_and_the_object_at_a_spot_in_reach(lab_map, obj):
    start = (1.6, 1.2, math.pi)
    plan = D.plan_drive(lab_map, start, arm_in_map(*start), obj, SIZE, SPOT)
    local = object_in_arm(plan.target, math.pi, obj)
    assert local == pytest.approx(plan.spot, abs=1e-6)
    assert abs(np.hypot(*local) - 0.25) <= 0.06 + 1e-9
    # the whole drive stays clear of walls, the table and the object's box
    box = rectangle(obj[0], obj[1], 0.0, 0.06, 0.06)
    m = D._with_object(lab_map, obj, SIZE, 0.0)
    assert any(n == "object" for n, _ in m.obstacles) and box.shape == (4, 2)
    p = start[:2]
    for q in plan.legs:
        assert m.check_path(p, q, math.pi, None, 0.0, 0.01) is None, (p, q)
        p = q
    assert plan.legs[-1] == pytest.approx(plan.target)


def test_an_object_behind_rose_is_not_run_over(lab_map):
    # Rose faces -x; the object 0.9 m behind her and a bit aside: a straight drive would sweep it
    start, obj = (1.6, 1.2, math.pi), (2.5, 1.35)
    plan = D.plan_drive(lab_map, start, arm_in_map(*start), obj, SIZE, SPOT)
    assert len(plan.legs) >= 2
    straight = D._with_object(lab_map, obj, SIZE, 0.0).check_path(start[:2], plan.target, math.pi, None, 0.0, 0.01)
    assert straight is not None and "object" in straight


def test_spot_against_a_wall_takes_another_spot(lab_map):
    # the object 0.2 m from the east wall, which Rose faces: the default spot would put her plate into the wall
    start, obj = (1.6, 1.2, math.pi), (0.2, 1.2)
    plan = D.plan_drive(lab_map, start, arm_in_map(*start), obj, SIZE, SPOT)
    assert plan.spot != SPOT or lab_map.check_pose(*plan.target, math.pi, None, 0.03) is None
    assert lab_map.check_pose(plan.target[0], plan.target[1], math.pi, None, 0.03) is None


def test_no_spot_is_a_drive_error(lab_map):
    start = (1.6, 1.2, math.pi)
    with pytest.raises(D.DriveError, match="no spot"):
        D.plan_drive(lab_map, start, arm_in_map(*start), (2.0, 3.55), SIZE, SPOT)   # on Dummy's table
    with pytest.raises(D.DriveError):
        D.plan_drive(lab_map, start, arm_in_map(*start), (float("nan"), 1.0), SIZE, SPOT)


def test_spots_start_with_the_given_one():
    s = D.spots(SPOT)
    assert s[0] == pytest.approx(SPOT)
    assert all(0.15 < np.hypot(*p) < 0.35 for p in s) and len(set(s)) == len(s)


# -- the action on the fake base ------------------------------------------------------------------
def make_rose(lab_map):
    return base_testing.make_rose(lab_map, arm_in_map)


def test_drive_to_object_brings_it_to_the_pickup_spot(lab_map):
    m, base = make_rose(lab_map)
    obj = (1.0, 1.45)
    memory = {"objects/eraser/position": {"frame": "map", "xyz": [obj[0], obj[1], 0.006], "yaw": 0.3},
              "objects/eraser/size": SIZE}
    ctx = FakeContext({"object": "objects/eraser"}, member=m, memory=memory)
    res = m.actions["drive_to_object"].execute(ctx)
    assert set(res) >= {"odom_error", "target", "legs", "spot", "moves", "x", "y"}
    # ground truth of the fake: the object lands within 2 cm of the spot in the true arm frame
    true_local = (np.linalg.inv(arm_in_map(*base.true)) @ [obj[0], obj[1], 0.15, 1.0])[:2]
    assert np.hypot(*(true_local - SPOT)) < 0.02, true_local
    assert abs(math.remainder(base.true[2] - math.pi, 2 * math.pi)) < math.radians(2)


def test_a_leg_that_ends_near_its_target_is_driven_not_unreachable(lab_map):
    """After move_base's max_moves an estimate within ~drive_accept of the leg's target is a result
    (reached false): the pickup measures the object and corrects; beyond it UNREACHABLE."""
    obj = (1.0, 1.45)
    memory = {"objects/eraser/position": {"frame": "map", "xyz": [obj[0], obj[1], 0.006], "yaw": 0.3},
              "objects/eraser/size": SIZE}
    m, base = make_rose(lab_map)
    assert m.drive_config["accept"] == pytest.approx(0.10)
    # a tolerance of 0.1 mm is never met (the closed loop stops an axis within 2 mm)
    ctx = FakeContext({"object": "objects/eraser", "tolerance": 0.0001}, member=m, memory=memory)
    res = m.actions["drive_to_object"].execute(ctx)
    assert res["reached"] is False and 0.0001 < res["distance"] <= 0.10
    true_local = (np.linalg.inv(arm_in_map(*base.true)) @ [obj[0], obj[1], 0.15, 1.0])[:2]
    assert np.hypot(*(true_local - SPOT)) < 0.02, true_local
    m, base = make_rose(lab_map)
    m.drive_config["accept"] = 0.0001
    ctx = FakeContext({"object": "objects/eraser", "tolerance": 0.0001}, member=m, memory=memory)
    with pytest.raises(RatsError) as e:
        m.actions["drive_to_object"].execute(ctx)
    assert e.value.code == ErrorCode.UNREACHABLE and "still" in e.value.message


def test_drive_to_object_without_a_position_or_to_nowhere_moves_nothing(lab_map):
    m, base = make_rose(lab_map)
    for memory, code in (({}, ErrorCode.MISSING_PARAM),
                         ({"objects/eraser/position": {"frame": "map", "xyz": [2.0, 3.55, 0.4]}}, ErrorCode.UNREACHABLE)):
        ctx = FakeContext({"object": "objects/eraser"}, member=m, memory=memory)
        with pytest.raises(RatsError) as e:
            m.actions["drive_to_object"].execute(ctx)
        assert e.value.code == code, e.value
    assert all(c[:2] == (0.0, 0.0) for c in base.commands)


def test_a_drive_while_holding_is_gentle(lab_map):
    m, base = make_rose(lab_map)
    cfg = m.base_config
    m.io.arm.f[:] = 0.008           # the fingers stand on the object (holding ends when they close past it)
    m.holding = True
    ctx = FakeContext({"x": 1.6, "y": 1.8}, member=m)
    m.actions["move_base"].execute(ctx)
    cmds = [c[:2] for c in base.commands]
    assert max(abs(v) for c in cmds for v in c) <= cfg["holding_v_max"] + 1e-9
    steps = [max(abs(a[0] - b[0]), abs(a[1] - b[1])) for a, b in zip(cmds, cmds[1:])]
    assert max(steps) <= cfg["holding_accel"] * cfg["control_period"] + 1e-9
    assert np.hypot(base.true[0] - 1.6, base.true[1] - 1.8) < 0.02
    # not holding: the usual speed
    m.holding = False
    base.commands.clear()
    m.actions["move_base"].execute(FakeContext({"x": 1.6, "y": 1.2}, member=m))
    assert max(abs(v) for c in base.commands for v in c[:2]) > cfg["holding_v_max"] + 0.01
