"""The arm member's actions with rats.testing.FakeContext and a fake arm (no ROS, no master)."""
import json
import math

import numpy as np
import pytest

import rats_ik
from rats import RatsError
from rats.protocol import encode
from rats_msgs.envelope import make_envelope
from rats.testing import FakeContext, run_action
from rats_msgs.error_codes import ErrorCode
from rats_youbot.arm_actions import ACTION_CLASSES, to_pose_matrix
from rats_youbot.member import ArmMember
from rats_youbot.testing import FakeArm, FakeClock

Q_REACH = np.array([2.2, 1.2, -2.0, 2.6, 2.0])
APPROACH_START = rats_ik.pose(0.15, 0.0, 0.09, 0.0, math.pi, 0.0)


def make(q=None, fingers=(0.0, 0.0), **kw):
    """A member on a fake arm. These tests are about arm control, so it moves without the
    signal light (require_light false); test_light.py tests the announcement itself."""
    clock = FakeClock()
    arm = FakeArm(clock, q=q, fingers=fingers)
    kw["config"] = dict({"require_light": False}, **kw.get("config", {}))
    return ArmMember("dummy", io=arm.io(), **kw), arm


def run(member, action, params=None):
    return member.actions[action].execute(FakeContext(params or {}, member=member))


def code_of(fn):
    with pytest.raises(RatsError) as e:
        fn()
    return e.value.code, e.value.message


def test_actions_and_schemas():
    m, _ = make()
    assert {c.id for c in ACTION_CLASSES} == {"candle", "fold", "move_joints", "move_to_pose", "approach",
                                              "gripper_open", "gripper_close"}
    d = m.describe()
    assert {a["id"] for a in d["actions"]} >= {c.id for c in ACTION_CLASSES} | {"safe"}
    for a in d["actions"]:
        assert a["description"] and isinstance(a["schema"], dict)
    # schema validation through the member's goal pipeline
    env = m.handle_goal(encode(make_envelope("dummy", "move_joints", {"q": [1, 2]})))
    assert env["header"]["error_code"] == ErrorCode.SCHEMA
    env = m.handle_goal(encode(make_envelope("dummy", "move_to_pose", {})))
    assert env["header"]["error_code"] == ErrorCode.MISSING_PARAM
    env = m.handle_goal(encode(make_envelope("dummy", "candle", {"speed": 3})))
    assert env["header"]["error_code"] == ErrorCode.SCHEMA


def test_candle_fold_and_feedback():
    m, arm = make()
    ctx = FakeContext({}, member=m)
    res = m.actions["candle"].execute(ctx)
    assert np.abs(arm.q - rats_ik.CANDLE).max() <= 0.01
    assert res["resends"] == 0 and len(res["q"]) == 5
    prog = [p for p, _, _ in ctx.feedback_log]
    assert len(prog) >= 3 and prog == sorted(prog) and prog[-1] == 1.0
    assert "q" in ctx.feedback_log[0][2]
    run(m, "fold")
    assert np.abs(arm.q - rats_ik.FOLD).max() <= 0.01


def test_move_joints_refuses_beyond_limits_without_sending():
    m, arm = make()
    code, msg = code_of(lambda: run(m, "move_joints", {"q": [6.5, 1.0, -1.0, 1.0, 1.0]}))
    assert code == ErrorCode.UNREACHABLE and "arm_joint_1" in msg
    assert arm.arm_commands == []
    run(m, "move_joints", {"q": Q_REACH.tolist()})
    assert np.abs(arm.q - Q_REACH).max() <= 0.01


def test_move_to_pose_six_vector_and_matrix():
    m, arm = make()
    T = rats_ik.fk(Q_REACH)
    res = run(m, "move_to_pose", {"pose": rats_ik.pose_to_xyzrpy(T).tolist()})
    assert res["config"] == "front_elbow_up" and not res["projected"]
    dp, dr = rats_ik.pose_error(T, rats_ik.fk(arm.q))
    assert np.abs(dp).max() < 0.005 and np.abs(dr).max() < math.radians(1)
    res = run(m, "move_to_pose", {"pose": T.tolist(), "frame": "local"})
    assert np.allclose(res["pose"][:3], T[:3, 3], atol=1e-6)


def test_move_to_pose_unreachable_no_motion():
    m, arm = make()
    code, msg = code_of(lambda: run(m, "move_to_pose", {"pose": [1.0, 0.0, 0.1, 0.0, math.pi, 0.0]}))
    assert code == ErrorCode.UNREACHABLE and "unreachable" in msg
    assert arm.arm_commands == []
    code, msg = code_of(lambda: run(m, "move_to_pose", {"pose": np.eye(4).tolist()[:3] + [[0, 0, 1, 1]]}))
    assert code == ErrorCode.SCHEMA and "last row" in msg
    bad = np.eye(4)
    bad[0, 0] = 2.0
    code, msg = code_of(lambda: run(m, "move_to_pose", {"pose": bad.tolist()}))
    assert code == ErrorCode.SCHEMA and "orthonormal" in msg
    assert arm.arm_commands == []


def test_move_to_pose_other_frame_via_lookup():
    m, arm = make()
    T = rats_ik.fk(Q_REACH)
    shift = np.eye(4)
    shift[:3, 3] = [0.5, 0.0, 0.0]            # arm_link_0 <- map: map = arm_link_0 shifted by -0.5 m
    m.io.transforms[("arm_link_0", "map")] = shift
    T_map = np.linalg.inv(shift) @ T
    res = run(m, "move_to_pose", {"pose": T_map.tolist(), "frame": "map"})
    assert np.allclose(res["pose"][:3], T[:3, 3], atol=1e-6)
    code, msg = code_of(lambda: run(m, "move_to_pose", {"pose": T_map.tolist(), "frame": "nowhere"}))
    assert code == ErrorCode.PRECONDITION and "nowhere" in msg


def test_approach_eight_steps_of_5mm_and_retreat():
    m, arm = make()
    run(m, "move_to_pose", {"pose": APPROACH_START.tolist()})
    n0 = len(arm.arm_commands)
    ctx = FakeContext({}, member=m)
    res = m.actions["approach"].execute(ctx)
    assert res["waypoints"] == 8
    assert len(arm.arm_commands) - n0 >= 8
    pts = np.array([rats_ik.fk(q)[:3, 3] for q in arm.arm_commands[n0:]]) - APPROACH_START[:3, 3]
    # the 8 waypoints 5 mm apart straight down along the gripper z, via points between them
    # (ArmWatcher.move via) within linear_tolerance of that line
    for k in range(1, 9):
        assert np.min(np.linalg.norm(pts - [0, 0, -0.005 * k], axis=1)) < 1e-6, k
    assert np.all(np.linalg.norm(pts[:, :2], axis=1) <= m.config["linear_tolerance"] + 1e-9)
    assert np.allclose(rats_ik.fk(arm.q)[:3, 3], APPROACH_START[:3, 3] + [0, 0, -0.04], atol=0.005)
    prog = [p for p, _, _ in ctx.feedback_log]
    assert prog == sorted(prog) and prog[-1] == pytest.approx(1.0)
    res = run(m, "approach", {"distance": -0.04})
    assert np.allclose(rats_ik.fk(arm.q)[:3, 3], APPROACH_START[:3, 3], atol=0.005)


def test_approach_unreachable_no_motion():
    m, arm = make(q=rats_ik.CANDLE)      # straight up: 4 cm further up is out of reach
    code, msg = code_of(lambda: run(m, "approach", {}))
    assert code == ErrorCode.UNREACHABLE and "waypoint 1 of 8" in msg
    assert arm.arm_commands == []


def test_gripper_close_on_object_then_safe_state_candle():
    m, arm = make()
    res = run(m, "gripper_open")
    assert res["holding"] is False and min(res["fingers"]) >= 0.0115 - 0.0006
    arm.object_width = 0.018
    res = run(m, "gripper_close")
    assert res["holding"] is True and res["width"] == pytest.approx(0.018, abs=0.001)
    assert arm.gripper_commands[-1] == (0.0, 0.0)
    # holding: fold is refused (nothing sent), the safe state is candle and keeps holding
    n = len(arm.arm_commands)
    code, msg = code_of(lambda: run(m, "fold"))
    assert code == ErrorCode.PRECONDITION and len(arm.arm_commands) == n
    m.safe_state()
    assert np.abs(arm.q - rats_ik.CANDLE).max() <= 0.01
    assert arm.gripper_commands[-1] == (0.0, 0.0)
    # empty gripper: the safe state is fold
    run(m, "gripper_open")
    arm.object_width = None
    res = run(m, "gripper_close")
    assert res["holding"] is False
    m.safe_state()
    assert np.abs(arm.q - rats_ik.FOLD).max() <= 0.01


def test_cost_is_read_only_and_scales_with_motion():
    m, arm = make()
    c_candle = m.handle_cost(encode(make_envelope("dummy", "candle", {})))
    assert c_candle[0] == 0
    expected = np.abs(rats_ik.CANDLE - rats_ik.FOLD).max() / (math.pi / 2)
    assert expected < c_candle[2] < expected + 1.0
    c_fold = m.handle_cost(encode(make_envelope("dummy", "fold", {})))
    assert c_fold[2] < c_candle[2]      # already folded
    code, msg, _ = m.handle_cost(encode(make_envelope("dummy", "move_to_pose", {"pose": [1, 0, 0.1, 0, 3.14, 0]})))
    assert code == ErrorCode.UNREACHABLE
    assert arm.arm_commands == [] and arm.gripper_commands == []


def test_failures_map_to_error_codes():
    m, arm = make()
    arm.frozen = True
    code, msg = code_of(lambda: run(m, "candle"))
    assert code == ErrorCode.HARDWARE and "stalled" in msg
    m, arm = make()
    arm.silent = True
    code, msg = code_of(lambda: run(m, "candle"))
    assert code == ErrorCode.HARDWARE and "joint states" in msg
    assert arm.arm_commands == []   # refused before sending: no reading to start from
    m, arm = make()
    arm.velocity = 0.05
    code, msg = code_of(lambda: run(m, "candle"))
    assert code == ErrorCode.TIMEOUT


def test_arm_lock_busy():
    import threading
    m, arm = make(config={"lock_timeout": 0.0})
    lk = m.lock("arm")                   # re-entrant (pickup runs candle etc. under it): another goal's thread holds it
    held, done = threading.Event(), threading.Event()

    def other_goal():
        with lk:
            held.set()
            done.wait(5.0)
    th = threading.Thread(target=other_goal, daemon=True)
    th.start()
    assert held.wait(5.0)
    try:
        code, msg = code_of(lambda: run(m, "candle"))
        assert code == ErrorCode.BUSY and "arm" in msg
        assert arm.arm_commands == []
        run(m, "gripper_open")           # the gripper has its own lock
    finally:
        done.set()
        th.join(5.0)
    run(m, "candle")


def test_cancel_stops_and_reports():
    m, arm = make()
    ctx = FakeContext({}, member=m)
    calls = {"n": 0}
    orig = arm.joints

    def joints():
        calls["n"] += 1
        if calls["n"] > 30:
            ctx.cancel()
        return orig()
    arm.joints = joints
    code, msg = code_of(lambda: m.actions["candle"].execute(ctx))
    assert code == ErrorCode.ABORTED_BY_CORE
    assert np.abs(arm.q - rats_ik.CANDLE).max() > 0.1


def test_full_pipeline_run_action():
    m, arm = make()
    result, mem = run_action(m.actions["move_joints"], {"q": Q_REACH.tolist()})
    assert np.allclose(result["q"], Q_REACH, atol=0.01)
    assert json.dumps(result)   # JSON-serialisable


def test_to_pose_matrix_errors():
    with pytest.raises(ValueError, match="4x4"):
        to_pose_matrix([1, 2, 3])
    with pytest.raises(ValueError, match="NaN"):
        to_pose_matrix([0, 0, float("nan"), 0, 0, 0])
    assert np.allclose(to_pose_matrix([0.1, 0.2, 0.3, 0, 0, 0])[:3, 3], [0.1, 0.2, 0.3])


def test_stale_joint_states_refused_before_sending():
    m, arm = make()
    orig = arm.joints
    arm.joints = lambda: (orig()[0], arm.clock.wall() - 3.0)    # newest reading 3 s old
    code, msg = code_of(lambda: run(m, "candle"))
    assert code == ErrorCode.HARDWARE and "3.0 s old" in msg
    assert arm.arm_commands == []


def test_holding_inferred_after_a_restart():
    m, arm = make(fingers=(0.009, 0.009))       # a member (re)started with the fingers on something
    assert m.holding
    m.safe_state()
    assert np.abs(arm.q - rats_ik.CANDLE).max() <= 0.01
    m2, arm2 = make()                           # fingers closed on nothing
    assert not m2.holding


def test_safe_action_reports_a_failed_safe_state():
    m, arm = make()
    run(m, "candle")
    arm.frozen = True
    env = m.handle_goal(encode(make_envelope("dummy", "safe", {})))
    assert env["header"]["error_code"] == ErrorCode.HARDWARE
    m.call_safe_state("test")                   # the runtime's path logs and does not raise


def test_the_readme_names_every_action_of_the_members():
    import os
    import re
    from rats_youbot.light import SignalLightMember
    from rats_youbot.rose import RoseMember
    readme = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "README.md")
    with open(readme) as f:
        text = f.read()
    documented = set()
    for line in text.splitlines():
        if line.startswith("| `"):                   # a table row: the ids in its first cell
            documented.update(re.findall(r"`(\w+)`", line.split("|")[1]))
        elif line.startswith("* `"):                 # a list item: its first id
            documented.add(re.match(r"\* `(\w+)", line).group(1))
    for member in (ArmMember("dummy"), RoseMember("rose"), SignalLightMember("signal_light")):
        missing = sorted(set(member.actions) - documented)
        assert not missing, "README.md has no table row or list item for %s's %s" % (member.id, missing)


def test_holding_ends_when_the_fingers_close_past_the_object():
    """The object slipping out of a closed gripper shows in the joint states: the fingers close
    below holding_min_width, and the member no longer counts as holding (fold is allowed again)."""
    clock = FakeClock()
    arm = FakeArm(clock, q=rats_ik.CANDLE, fingers=(0.008, 0.008))
    m = ArmMember("dummy", io=arm.io(), config={"require_light": False})
    m.holding = True
    assert m.holding
    arm.f[:] = 0.0003           # slipped out: the fingers went on closing
    assert not m.holding


@pytest.mark.parametrize("tolerance,within", [(0.001, True), (1.0, False)])
def test_linear_approach_stays_on_its_line_near_the_stretched_arm(tolerance, within):
    """The driver moves each joint at its own pace (FakeArm as lab_sim: every joint at the
    velocity limit, each stopping at its target). Near the stretched arm a 5 mm step of the
    approach is up to 0.13 rad of the elbow: commanded at once, the fingers swept 16 mm off the
    line (Dummy's into Rose's in lab_sim's give handover). Through via points (linear_tolerance
    1 mm) the tool point stays within 1.5 mm of the line; without them (tolerance 1 m) it does not."""
    q0 = [2.9496, 2.0711, -1.379, 1.2539, 2.9234]     # Dummy at the stand-off of a handover at full reach
    m, arm = make(q=q0, config={"linear_tolerance": tolerance})
    path = []
    arm.clock.hooks.append(lambda dt: path.append(rats_ik.fk(arm.q)[:3, 3].copy()))
    T0 = rats_ik.fk(q0)
    run(m, "approach", {"distance": 0.04})
    a, b = T0[:3, 3], T0[:3, 3] + 0.04 * T0[:3, 2]
    off = max(float(np.linalg.norm(np.cross(p - a, b - a))) / 0.04 for p in path)
    assert np.linalg.norm(rats_ik.fk(arm.q)[:3, 3] - b) < 0.002
    assert (off < 0.0015) == within, off
