"""The youBot handover step with fake members (no ROS): each variant's message sequence and k,
the action order (the giver never opens before the receiver holds), a missed grasp →
HANDOVER_FAILED with both arms safe, the negotiation's drive, the log in result and memory, and
`rats check` refusing members without the handover actions. Plus the member actions on a fake arm."""
import math
import threading

import numpy as np
import pytest

import rats_ik
from rats import RatsError
from rats.core import Core
from rats.handover import required_actions, set_handover
from rats.memory import DictMemory
from rats.testing import Heartbeats
from rats_msgs.error_codes import ErrorCode
from rats_youbot import handover as H
from rats_youbot.member import ArmMember
from rats_youbot.testing import FakeArm, FakeClock

DUMMY = rats_ik.pose(2.0, 3.45, 0.40, 0.0, 0.0, -math.pi / 2)
ROSE_BASE_TO_ARM = 0.143


class FakeLab:
    """Dummy (fixed) and Rose (mobile): the handover actions' effects on tool poses, grippers and
    Rose's base; every call recorded as (agent, action)."""

    def __init__(self, rose_arm_xy=(2.0, 2.75), miss=False, holder="rose", drive_error=0.05, blocked=None):
        self.blocked = blocked      # (agent, action) whose arm stalls short of its target
        self.calls = []
        self.lock = threading.Lock()
        self.base = {"dummy": DUMMY.copy(), "rose": rats_ik.pose(rose_arm_xy[0], rose_arm_xy[1], 0.15, 0, 0, math.pi)}
        self.tool = {"dummy": None, "rose": None}
        self.holding = {"dummy": holder == "dummy", "rose": holder == "rose"}
        self.open = {"dummy": False, "rose": False}
        self.miss = miss
        self.drive_error = drive_error
        self.events = []

    def rose_base_xy(self):
        T = self.base["rose"]
        return T[:2, 3] - ROSE_BASE_TO_ARM * T[:2, 0]

    def send(self, agent, action, params, timeout, cancel):
        if action == "handover_prepare" and params.get("dry_run"):
            action = "plan"           # no motion: the planned pose at the handover pose
        with self.lock:
            self.calls.append((agent, action))
        if action == "plan":
            return {"pose": params["pose"], "dry_run": True}
        if (agent, action) == self.blocked:
            raise RatsError(ErrorCode.HARDWARE, "%s arm: stalled short of the target after re-sending the command" % agent,
                            {"reason": "stalled"})
        if action == "arm_base":
            return {"pose": self.base[agent].tolist(), "frame": "map", "holding": self.holding[agent],
                    "mobile": agent == "rose"}
        if action == "loc":
            x, y = self.rose_base_xy()
            return {"x": x, "y": y, "yaw": math.pi, "frame": "map"}
        if action == "move_base":
            now = self.rose_base_xy()
            v = np.array([params["x"], params["y"]]) - now
            self.base["rose"][:2, 3] += v * (1.0 - self.drive_error)
            return {"x": params["x"], "y": params["y"]}
        if action == "handover_prepare":
            if params.get("open"):
                self._gripper(agent, True)
            T = np.array(params["pose"], float)
            T[:3, 3] -= params["standoff"] * T[:3, 2]
            self.tool[agent] = T
            return {"pose": T.tolist()}
        if action in ("handover_approach", "handover_retreat"):
            sign = 1.0 if action == "handover_approach" else -1.0
            T = self.tool[agent].copy()
            T[:3, 3] += sign * params["distance"] * T[:3, 2]
            self.tool[agent] = T
            return {"pose": T.tolist()}
        if action == "gripper_open":
            self._gripper(agent, True)
            return {"holding": False}
        if action == "gripper_close":
            other = "rose" if agent == "dummy" else "dummy"
            got = not self.miss and self.holding[other]
            self._gripper(agent, False, got)
            return {"holding": got, "width": 0.018 if got else 0.0}
        if action == "candle":
            self.tool[agent] = None
            return {}
        raise RatsError(ErrorCode.UNKNOWN_ACTION, action)

    def _gripper(self, agent, opening, got=False):
        with self.lock:
            if opening:
                assert not (self.holding[agent] and not any(self.holding[o] for o in self.holding if o != agent)), \
                    "%s opened while nobody else holds the object" % agent
                self.open[agent], self.holding[agent] = True, False
            else:
                self.open[agent], self.holding[agent] = False, got
            self.events.append((agent, "open" if opening else "close"))


ACTIONS = list(H.REQUIRED_ACTIONS)


_HEARTBEATS = []


@pytest.fixture(autouse=True)
def youbot_handover():
    """The core's handover step = the youBot one for each test, the default again afterwards;
    the fake members' heartbeats end with the test."""
    step = H.register()
    yield step
    set_handover(None)
    while _HEARTBEATS:
        _HEARTBEATS.pop().stop()


def make_core(lab):
    """A core with dummy and rose registered; they beat like live members (their runtime's
    heartbeat thread), so a negotiation slower than the core's 5 s loss timeout on a loaded
    machine is still a negotiation, not MEMBER_LOST."""
    core = Core(DictMemory(), send=lab.send)
    for mid in ("dummy", "rose"):
        acts = ACTIONS + (["move_base", "loc"] if mid == "rose" else [])
        code, msg = core.register(mid, {"member_id": mid, "actions": [{"id": a, "description": a} for a in acts],
                                        "pid": 1, "host": "h"})
        assert code == 0, msg
    _HEARTBEATS.append(Heartbeats(core, ("dummy", "rose")))
    return core


def task(giver="rose", receiver="dummy", variant="give"):
    return "steps:\n  - handover: {giver: %s, receiver: %s, variant: %s}\n" % (giver, receiver, variant)


def motions(lab):
    return [c for c in lab.calls if c[1] not in ("arm_base", "loc", "move_base", "plan")]


EXPECTED = {
    "give": ([("rose", "dummy", "ack"), ("dummy", "rose", "ack"), ("rose", "dummy", "ack"), ("dummy", "rose", "release")],
             [("rose", "handover_prepare"), ("dummy", "handover_prepare"), ("dummy", "handover_approach"),
              ("dummy", "gripper_close"), ("rose", "gripper_open"), ("dummy", "handover_retreat")]),
    "take": ([("dummy", "rose", "request"), ("rose", "dummy", "ack"), ("dummy", "rose", "ack"), ("rose", "dummy", "ack"),
              ("dummy", "rose", "release")],
             [("dummy", "handover_prepare"), ("rose", "handover_prepare"), ("rose", "handover_approach"),
              ("dummy", "gripper_close"), ("rose", "gripper_open"), ("dummy", "handover_retreat")]),
    "rendezvous": ([("dummy", "rose", "ack"), ("rose", "dummy", "ack"), ("dummy", "rose", "ack"), ("rose", "dummy", "ack"),
                    ("dummy", "rose", "release")], None),
}


T_PARTS = {"give": {"move_A", "move_B", "near_B", "close_B", "open_A", "near_B_retreat"},
           "take": {"move_A", "move_B", "near_B", "close_A", "open_B", "near_A_retreat"},
           "rendezvous": {"move_A", "move_B", "near_A", "near_B", "close_A", "open_B", "near_A_retreat"}}


@pytest.mark.parametrize("variant", ["give", "take", "rendezvous"])
def test_variant_message_sequence_and_k(variant):
    lab = FakeLab()
    core = make_core(lab)
    out = core.run_task_text(task(variant=variant))
    log = out["handovers"][0]
    seq, acts = EXPECTED[variant]
    assert log["k"] == H.K_EXPECTED[variant] == len(seq)
    assert [(m["from"], m["to"], m["kind"].split(":")[0]) for m in log["messages"]] == seq
    if acts is not None:
        assert motions(lab)[:len(acts)] == acts
    else:   # rendezvous: both prepare and approach (in parallel) before the receiver closes
        ms = motions(lab)
        i_close = ms.index(("dummy", "gripper_close"))
        assert {("rose", "handover_prepare"), ("dummy", "handover_prepare"), ("rose", "handover_approach"),
                ("dummy", "handover_approach")} <= set(ms[:i_close])
        assert ms[i_close + 1:i_close + 3] == [("rose", "gripper_open"), ("dummy", "handover_retreat")]
    # both to candle at the end; the object changed hands; the giver opened only after the receiver held
    assert set(motions(lab)[-2:]) == {("rose", "candle"), ("dummy", "candle")}
    assert lab.holding == {"dummy": True, "rose": False}
    assert lab.events.index(("dummy", "close")) < lab.events.index(("rose", "open"))
    # the log: result, memory, fields
    assert log["variant"] == variant and log["j"] >= 1 and log["t"] >= 0.0
    assert log["iota"] == pytest.approx(0.0, abs=1e-6)      # fake arms reach exactly
    # each term of SPEC §8's formula under its own key (near_X the approach, near_X_retreat the retreat)
    assert set(log["t_parts"]) == {"negotiation", "candle"} | T_PARTS[variant]
    assert core.memory.get("handover/log/0/k") == log["k"]
    assert core.memory.get("handover/log/0/variant") == variant


def test_dummy_to_rose_give_works_the_other_way_round():
    lab = FakeLab(holder="dummy")
    out = make_core(lab).run_task_text(task(giver="dummy", receiver="rose"))
    assert out["handovers"][0]["k"] == 4 and lab.holding == {"dummy": False, "rose": True}


@pytest.mark.parametrize("variant", ["give", "take", "rendezvous"])
def test_receiver_that_misses_fails_class_3_giver_keeps_object_both_safe(variant):
    lab = FakeLab(miss=True)
    core = make_core(lab)
    with pytest.raises(RatsError) as e:
        core.run_task_text(task(variant=variant))
    assert e.value.code == ErrorCode.HANDOVER_FAILED
    assert ("rose", "gripper_open") not in lab.calls             # the giver never opened
    assert lab.holding["rose"] and not lab.holding["dummy"]
    ms = motions(lab)
    assert set(ms[-2:]) == {("rose", "candle"), ("dummy", "candle")}
    assert ("dummy", "handover_retreat") in ms                      # the receiver backed off first
    log = core.memory.get("handover/log/0")
    assert log["error_code"] == int(ErrorCode.HANDOVER_FAILED) and log["k"] < H.K_EXPECTED[variant]


def test_far_rose_drives_during_negotiation_and_j_counts_rounds():
    lab = FakeLab(rose_arm_xy=(2.05, 1.9))      # 1.55 m from Dummy: out of reach
    out = make_core(lab).run_task_text(task())
    log = out["handovers"][0]
    assert 2 <= log["j"] <= 4 and ("rose", "move_base") in lab.calls
    assert log["k"] == 4          # negotiation messages are not counted
    d = np.linalg.norm(lab.base["rose"][:2, 3] - DUMMY[:2, 3])
    assert d == pytest.approx(log["negotiation"]["distance"], abs=1e-3) and d < 1.0


def test_negotiation_that_cannot_succeed_is_class_2_and_nothing_moves():
    lab = FakeLab(rose_arm_xy=(2.05, 1.9), drive_error=1.0)    # the base never gets anywhere
    core = make_core(lab)
    with pytest.raises(RatsError) as e:
        core.run_task_text(task())
    assert e.value.code == ErrorCode.NEGOTIATION_FAILED and e.value.params["j"] == 10
    assert motions(lab) == []
    # failure class 2 keeps its rounds in the handover log (memory) to be read afterwards
    log = core.memory.get("handover/log/0")
    assert log["j"] == 10 and log["error_code"] == int(ErrorCode.NEGOTIATION_FAILED)
    rounds = log["negotiation"]["rounds"]
    assert len(rounds) == 10 and all("reached_xy" in r and r["proposal"] for r in rounds)


def test_preconditions():
    lab = FakeLab(holder="nobody")
    with pytest.raises(RatsError) as e:
        make_core(lab).run_task_text(task())
    assert e.value.code == ErrorCode.PRECONDITION and motions(lab) == []


def test_check_refuses_members_without_the_handover_actions():
    assert set(required_actions()) == set(H.REQUIRED_ACTIONS)
    core = Core(DictMemory(), send=lambda *a: {})
    for mid in ("dummy", "rose"):
        acts = ["candle", "gripper_open", "gripper_close"] if mid == "dummy" else ACTIONS
        core.register(mid, {"member_id": mid, "actions": [{"id": a, "description": a} for a in acts],
                            "pid": 1, "host": "h"})
    with pytest.raises(RatsError) as e:
        core.load_task(task())
    assert e.value.code == ErrorCode.UNKNOWN_ACTION and "dummy" in e.value.message and "handover_prepare" in e.value.message


# ---- the member actions on a fake arm ----------------------------------------------------------
@pytest.fixture
def dummy():
    clock = FakeClock()
    arm = FakeArm(clock, q=rats_ik.CANDLE)
    io = arm.io()
    io.transforms[("map", "arm_link_0")] = DUMMY
    io.transforms[("arm_link_0", "map")] = np.linalg.inv(DUMMY)
    m = ArmMember("dummy", io=io, config={"require_light": False})   # about the handover motions, not the light
    m.io.clock.sleep = clock.sleep
    return m


def test_member_offers_the_handover_actions(dummy):
    assert set(H.REQUIRED_ACTIONS) <= set(dummy.actions)


def test_prepare_approach_retreat_move_linearly_in_map(dummy):
    T = rats_ik.pose(2.0, 2.95, 0.55, 0.0, 0.0, -math.pi / 2) @ rats_ik.pose(0, 0, 0, 0, math.pi / 2, 0)
    base = dummy.run_local("arm_base", {})
    assert np.allclose(base["pose"], DUMMY, atol=1e-6) and base["mobile"] is False
    r = dummy.run_local("handover_prepare", {"pose": T.tolist(), "standoff": 0.04})
    pre = np.array(r["pose"])
    assert np.linalg.norm(pre[:3, 3] - (T[:3, 3] - 0.04 * T[:3, 2])) < 0.003
    a = np.array(dummy.run_local("handover_approach", {})["pose"])
    assert np.linalg.norm(a[:3, 3] - T[:3, 3]) < 0.003
    b = np.array(dummy.run_local("handover_retreat", {"distance": 0.02})["pose"])
    assert np.linalg.norm(b[:3, 3] - (T[:3, 3] - 0.02 * T[:3, 2])) < 0.003


def test_prepare_out_of_reach_is_unreachable_and_nothing_moves(dummy):
    far = rats_ik.pose(2.0, 2.0, 0.55, 0.0, math.pi / 2, -math.pi / 2)
    n = len(dummy.io.arm.arm_commands)
    with pytest.raises(RatsError) as e:
        dummy.run_local("handover_prepare", {"pose": far.tolist()})
    assert e.value.code == ErrorCode.UNREACHABLE and len(dummy.io.arm.arm_commands) == n


@pytest.mark.parametrize("variant", ["take", "rendezvous"])
def test_take_and_rendezvous_store_the_receivers_grasp_for_the_place(variant):
    """The tidy-up's place after a take or rendezvous (tidy_up.test runs give) reads the receiver's
    grasp offset like after give: its pose there follows the giver's planned pose (dry_run)."""
    lab = FakeLab()
    core = make_core(lab)
    core.run_task_text(task(variant=variant))
    assert core.memory.get("handover/grasp/dummy") == pytest.approx(-H.HANDOVER_DEFAULTS["tau"], abs=1e-4)
    assert core.memory.get("handover/grasp/rose") == 0.0 and lab.holding == {"dummy": True, "rose": False}


def test_a_second_handover_mirrors_the_off_centre_grasp_through_the_object_centre():
    """Rose grips the object centred; Dummy receives it T_τ off-centre (memory handover/grasp);
    handing it back, Rose's grasp lands T_τ on the other side of the centre, not 2 T_τ away."""
    lab = FakeLab()
    core = make_core(lab)
    tau = H.HANDOVER_DEFAULTS["tau"]
    core.run_task_text(task())
    assert core.memory.get("handover/grasp/dummy") == pytest.approx(-tau, abs=1e-4)
    assert core.memory.get("handover/grasp/rose") == 0.0
    seen = {}
    send = lab.send

    def spy(agent, action, params, timeout, cancel):
        out = send(agent, action, params, timeout, cancel)
        if action == "handover_approach" and agent == "rose":
            seen["rose"] = np.array(out["pose"])
        if action == "handover_prepare" and agent == "dummy" and not params.get("dry_run"):
            seen["dummy"] = np.array(out["pose"])
        return out
    core.send = spy
    core.run_task_text(task(giver="dummy", receiver="rose"))
    d, r = seen["dummy"], seen["rose"]
    centre = d[:3, 3] - tau * d[:3, 0]            # Dummy's grasp offset -tau along its x
    along = np.dot(r[:3, 3] - centre, d[:3, 0])
    assert abs(along) == pytest.approx(tau, abs=1e-6) and np.sign(along) == -1.0
    assert core.memory.get("handover/grasp/rose") == pytest.approx(tau, abs=1e-4)


def test_poses_rounded_in_json_become_valid_pose_params_again():
    from rats_youbot.arm_actions import to_pose_matrix
    T = rats_ik.pose(2.0, 2.9, 0.53, 0.3, -0.7, 1.9)
    rounded = np.round(T, 6)
    back = H._as_matrix(rounded.tolist())
    assert np.abs(back - T).max() < 2e-6
    to_pose_matrix(back)        # orthonormal and right-handed: accepted by handover_prepare


def test_an_arm_blocked_on_its_way_fails_class_3_naming_the_cause_both_safe():
    """Dummy's arm stalls on the way to its stand-off (in lab_sim: Rose 24 cm from where her thesis
    localization put her, the arms met): HANDOVER_FAILED whose message says the arm was blocked,
    the giver keeps the object, both arms in candle, nothing left running."""
    lab = FakeLab(blocked=("dummy", "handover_prepare"))
    core = make_core(lab)
    with pytest.raises(RatsError) as e:
        core.run_task_text(task(variant="give"))
    assert e.value.code == ErrorCode.HANDOVER_FAILED
    assert "blocked on the way" in e.value.message and "stalled" in e.value.message
    assert lab.holding["rose"] and not lab.holding["dummy"] and ("rose", "gripper_open") not in lab.calls
    assert set(motions(lab)[-2:]) == {("rose", "candle"), ("dummy", "candle")}
    log = core.memory.get("handover/log/0")
    assert log["error_code"] == int(ErrorCode.HANDOVER_FAILED) and log["k"] == 1


def test_rendezvous_shares_follow_the_joint_effort_within_bounds():
    so = 0.04
    assert H.rendezvous_shares(so, 0.2, 0.2) == pytest.approx((0.02, 0.02))
    a, b = H.rendezvous_shares(so, 0.4, 0.2)            # A twice the effort per metre: a third of the way
    assert a + b == pytest.approx(so) and a == pytest.approx(so / 3)
    assert 0.4 * a == pytest.approx(0.2 * b)            # both stretches take the same joint travel
    a, b = H.rendezvous_shares(so, 10.0, 0.01, 0.25)    # never less than a quarter each
    assert (a, b) == pytest.approx((0.01, 0.03))
    assert H.rendezvous_shares(so, None, 0.3) == pytest.approx((0.02, 0.02))   # unknown: even
    assert H.rendezvous_shares(so, 0.0, 0.3) == pytest.approx((0.02, 0.02))


class EffortLab(FakeLab):
    """FakeLab whose dry runs tell the stretch's joint effort (dummy near full stretch: 3x rose's)
    and which records the linear stretches' distances."""
    EFFORT = {"dummy": 0.6, "rose": 0.2}

    def __init__(self, **kw):
        super().__init__(**kw)
        self.stretch = {}

    def send(self, agent, action, params, timeout, cancel):
        if action == "handover_prepare" and params.get("dry_run"):
            with self.lock:
                self.calls.append((agent, "plan"))
            return {"pose": params["pose"], "dry_run": True, "q": [self.EFFORT[agent], 0, 0, 0, 0],
                    "q_standoff": [0.0] * 5}
        if action in ("handover_prepare", "handover_approach"):
            with self.lock:
                self.stretch.setdefault(agent, {})[action] = params.get("standoff", params.get("distance"))
        return super().send(agent, action, params, timeout, cancel)


def test_rendezvous_splits_the_standoff_so_both_arrive_together():
    lab = EffortLab()
    log = make_core(lab).run_task_text(task(variant="rendezvous"))["handovers"][0]
    so = H.HANDOVER_DEFAULTS["standoff"]
    d, r = lab.stretch["dummy"], lab.stretch["rose"]
    assert d["handover_prepare"] == d["handover_approach"] == pytest.approx(so / 4)   # 3x effort, capped share
    assert r["handover_prepare"] == r["handover_approach"] == pytest.approx(3 * so / 4)
    assert log["approach_shares"] == {"dummy": pytest.approx(so / 4), "rose": pytest.approx(3 * so / 4)}
    assert log["iota"] == pytest.approx(0.0, abs=1e-6)   # the two stretches still meet at the handover pose
    assert lab.holding == {"dummy": True, "rose": False}


def test_the_readme_table_lists_every_handover_key():
    """One table for the step's parameters: the core's ~handover/<key> and memory handover/config."""
    import os
    import re
    readme = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "README.md")
    with open(readme) as f:
        rows = set(re.findall(r"^\| `(\w+)` \| ", f.read(), re.M))
    assert set(H.HANDOVER_DEFAULTS) <= rows, sorted(set(H.HANDOVER_DEFAULTS) - rows)
