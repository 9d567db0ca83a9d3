"""Where the handover's receiver grasps and how it checks its grasp before the giver opens
(issue 17 item 4; rats_youbot.handover_grasp, no ROS): the aim into the free part of the object
the giver's grasp leaves for any length and giver offset, the check of a close against the
object's declared width, the re-aim; and the handover step with fake members (the I/O injected):
the aim it uses, a failed check answered by one regrasp with the giver still holding, a second
failure HANDOVER_FAILED, every attempt logged, the thesis rule unchanged."""
import math

import numpy as np
import pytest

from rats import RatsError
from rats_msgs.error_codes import ErrorCode
from rats_youbot import handover as H
from rats_youbot import handover_grasp as G

from test_handover import FakeLab, make_core, motions, task, youbot_handover  # noqa: F401 (fixture)

F = H.HANDOVER_DEFAULTS["finger_width"]
C = H.HANDOVER_DEFAULTS["grasp_clearance"]
M = H.HANDOVER_DEFAULTS["grasp_margin"]
ERASER = [0.060, 0.018, 0.012]      # lab.yaml's object, as the tidy-up declares it in the memory


def fingers_on_object(length, delta, shift, f=F):
    """(margin of the receiver's finger inside the object's end, gap to the giver's finger) m, along
    the giver's x from its tool point: the object [delta - l/2, delta + l/2], the giver's finger
    [-f/2, f/2], the receiver's [shift - f/2, shift + f/2]."""
    lo, hi = shift - f / 2, shift + f / 2
    inside = min(lo - (delta - length / 2), (delta + length / 2) - hi)
    gap = lo - f / 2 if shift > 0 else -f / 2 - hi
    return inside, gap


def test_the_eraser_held_centred_is_grasped_in_the_middle_of_its_free_part():
    a = G.aim(ERASER[0], 0.0, F, C, M)
    assert a.fits and a.side == 1 and a.shift == pytest.approx(0.019)
    inside, gap = fingers_on_object(ERASER[0], 0.0, a.shift)
    assert inside == pytest.approx(0.003) and gap == pytest.approx(0.003)
    # the former fixed T_tau put the receiver's finger 4 mm past the eraser's end (lab_sim: 3.5-4.8 mm)
    assert fingers_on_object(ERASER[0], 0.0, H.HANDOVER_DEFAULTS["tau"])[0] == pytest.approx(-0.004)


# every length with every offset at which the giver's fingers are still on the object
HELD = [(length, delta) for length in (0.040, 0.050, 0.060, 0.080, 0.120, 0.200)
        for delta in (-0.030, -0.012, -0.004, 0.0, 0.003, 0.015, 0.026) if abs(delta) <= length / 2 - F / 2]


@pytest.mark.parametrize("length, delta", HELD)
def test_the_aim_keeps_both_fingers_on_the_object_and_off_the_givers_for_any_length_and_offset(length, delta):
    a = G.aim(length, delta, F, C, M)
    inside, gap = fingers_on_object(length, delta, a.shift)
    free = max(side * delta + length / 2 for side in (1, -1)) - F / 2       # the longer free part
    assert a.fits == (free >= F + C + M - 1e-12)
    assert gap >= C - 1e-9                      # never on the giver's fingers
    if a.fits:
        assert inside >= M - 1e-9               # both fingers on the object, the margin kept
        assert inside == pytest.approx(gap - C + M)   # in the middle: the spare room split evenly
    # the side with the longer free part: the object's centre's side
    assert a.side == (1 if delta >= 0 else -1)


def test_a_giver_off_centre_from_an_earlier_handover_is_grasped_on_its_long_side():
    # Dummy took the eraser 19 mm off its centre and hands it back: the object's centre at -19 mm
    a = G.aim(ERASER[0], -0.019, F, C, M)
    assert a.side == -1 and a.fits
    assert a.free == pytest.approx((0.008, 0.049))
    inside, gap = fingers_on_object(ERASER[0], -0.019, a.shift)
    assert inside > 0.01 and gap > 0.01


def test_an_object_too_short_for_a_second_grasp_keeps_the_fingers_apart():
    a = G.aim(0.030, 0.0, F, C, M)
    assert not a.fits and a.shift == pytest.approx(F + C)     # the nearest centre clear of the giver


@pytest.mark.parametrize("closed, kind", [
    ({"holding": True, "width": 0.0173, "fingers": [0.0085, 0.0088]}, "ok"),      # Rose's pick in lab_sim
    ({"holding": True, "width": 0.0169, "fingers": [0.0070, 0.0099]}, "ok"),      # the axis 1.5 mm aside
    ({"holding": False, "width": 0.0, "fingers": [0.0, 0.0]}, "nothing"),
    ({"holding": True, "width": 0.0163, "fingers": [0.0064, 0.0099]}, "ok"),      # aimed, lab_sim seed 1 run 1
    ({"holding": True, "width": 0.0147, "fingers": [0.0081, 0.0066]}, "ok"),      # aimed, the handover rostest
    ({"holding": True, "width": 0.0120, "fingers": [0.0060, 0.0060]}, "narrow"),  # fingers past the end
    ({"holding": True, "width": 0.0215, "fingers": [0.0115, 0.0100]}, "wide"),    # a finger on something else
    ({"holding": True, "width": 0.0105, "fingers": [0.0090, 0.0015]}, "narrow"),  # one finger wholly past the end
    ({"holding": True, "width": 0.0163, "fingers": [0.0056, 0.0107]}, "ok"),      # the axis 2.5 mm aside (lab_sim)
    ({"holding": True, "width": 0.0150, "fingers": [0.0035, 0.0115]}, "uneven"),  # one finger stopped early
])
def test_the_check_against_the_declared_width(closed, kind):
    d = H.HANDOVER_DEFAULTS
    chk = G.check_grasp(closed, ERASER[1], d["grasp_width_below"], d["grasp_width_above"], d["grasp_finger_tolerance"])
    assert chk.kind == kind and chk.ok == (kind == "ok") and chk.why


def test_without_a_declared_width_only_the_holding_flag_counts():
    assert G.check_grasp({"holding": True, "width": 0.005}, None, 0.005, 0.002, 0.004).kind == "unchecked"
    assert not G.check_grasp({"holding": False, "width": 0.0}, None, 0.005, 0.002, 0.004).ok


def test_the_reaim_tries_the_other_side_first_then_nearer_the_giver():
    first = G.aim(ERASER[0], 0.0, F, C, M)
    other, same = G.next_aims(ERASER[0], 0.0, F, C, M, first, "narrow")
    assert other.side == -1 and other.shift == pytest.approx(-0.019)
    assert same.side == 1 and F + C <= same.shift < first.shift
    assert G.next_aims(ERASER[0], 0.0, F, C, M, first, "wide")[1].shift == pytest.approx(first.shift)
    # the other side too short (a giver far off centre): the same side only
    off = G.aim(ERASER[0], 0.024, F, C, M)
    aims = G.next_aims(ERASER[0], 0.024, F, C, M, off, "nothing")
    assert [a.side for a in aims] == [1]


# ---- the handover step (fake members) ----------------------------------------------------------
class GraspLab(FakeLab):
    """FakeLab whose receiver's (Dummy's) closes give the scripted results in turn (the last one
    repeated), the receiver's tool point at each close recorded along the giver's tool x from the
    giver's (``shifts``), and prepares at ``unreachable`` shifts refused (UNREACHABLE, no motion)."""

    def __init__(self, closes, unreachable=(), **kw):
        super().__init__(**kw)
        self.closes, self.unreachable, self.along = list(closes), unreachable, []

    def _along(self, T):
        g = self.tool["rose"]
        return float(np.dot(np.asarray(T, float)[:3, 3] - g[:3, 3], g[:3, 0]))

    def send(self, agent, action, params, timeout, cancel):
        if action == "handover_prepare" and agent == "dummy" and not params.get("dry_run") \
                and self.tool["rose"] is not None:
            along = self._along(params["pose"])
            if any(abs(along - u) < 1e-4 for u in self.unreachable):
                with self.lock:
                    self.calls.append((agent, "refused"))
                raise RatsError(ErrorCode.UNREACHABLE, "dummy handover_prepare: out of reach")
        if action == "gripper_close" and agent == "dummy":
            with self.lock:
                self.calls.append((agent, action))
                self.along.append(self._along(self.tool["dummy"]))
            r = self.closes.pop(0) if len(self.closes) > 1 else self.closes[0]
            self._gripper(agent, False, r["holding"])
            return dict(r)
        return super().send(agent, action, params, timeout, cancel)

    def shifts(self):
        """The receiver's tool point along the giver's x from the giver's at each close (m)."""
        return list(self.along)


GOOD = {"holding": True, "width": 0.0173, "fingers": [0.0085, 0.0088]}
NARROW = {"holding": True, "width": 0.0120, "fingers": [0.0060, 0.0060]}
NOTHING = {"holding": False, "width": 0.0, "fingers": [0.0, 0.0]}


def eraser_core(lab, config=None):
    core = make_core(lab)
    core.memory.set("objects/eraser", {"size": ERASER, "held_by": "rose"})
    core.memory.set("handover/grasp/rose", 0.0)
    if config:
        core.memory.set("handover/config", config)
    return core


def test_the_receiver_grasps_the_middle_of_the_free_part_and_takes_the_object_over():
    lab = GraspLab([GOOD])
    core = eraser_core(lab)
    log = core.run_task_text(task())["handovers"][0]
    assert lab.shifts() == [pytest.approx(0.019, abs=1e-6)]            # was T_tau = 26 mm: 4 mm past the end
    assert fingers_on_object(ERASER[0], 0.0, lab.shifts()[0])[0] >= M
    g = log["grasp"]
    assert g["rule"] == "aimed" and g["object"] == "objects/eraser" and g["size"] == ERASER
    assert [a["check"] for a in g["attempts"]] == ["ok"] and g["attempts"][0]["shift"] == pytest.approx(0.019)
    assert core.memory.get("handover/log/0")["grasp"]["attempts"][0]["check"] == "ok"
    assert core.memory.get("objects/eraser/held_by") == "dummy"
    assert core.memory.get("handover/grasp/dummy") == pytest.approx(-0.019, abs=1e-4)


@pytest.mark.parametrize("variant", ["give", "take", "rendezvous"])
def test_a_failed_check_is_answered_by_one_regrasp_with_the_giver_still_holding(variant):
    lab = GraspLab([NARROW, GOOD])
    core = eraser_core(lab)
    log = core.run_task_text(task(variant=variant))["handovers"][0]
    assert lab.holding == {"dummy": True, "rose": False} and log["k"] == H.K_EXPECTED[variant]
    ms = motions(lab)
    i = ms.index(("dummy", "gripper_close"))
    assert ms[i:i + 7] == [("dummy", "gripper_close"), ("dummy", "gripper_open"), ("dummy", "handover_retreat"),
                           ("dummy", "handover_prepare"), ("dummy", "handover_approach"), ("dummy", "gripper_close"),
                           ("rose", "gripper_open")]       # the giver opens only after the second check passed
    assert lab.shifts() == [pytest.approx(0.019, abs=1e-6), pytest.approx(-0.019, abs=1e-6)]   # the other side
    assert [a["check"] for a in log["grasp"]["attempts"]] == ["narrow", "ok"]
    assert "regrasp_" + ("B" if variant == "give" else "A") in log["t_parts"]
    assert log["iota"] == pytest.approx(0.0, abs=1e-6)        # measured against the aim it took
    assert core.memory.get("handover/grasp/dummy") == pytest.approx(0.019, abs=1e-4)


def test_a_second_failed_check_fails_class_3_the_giver_keeps_the_object_both_safe():
    lab = GraspLab([NARROW, NOTHING])
    core = eraser_core(lab)
    with pytest.raises(RatsError) as e:
        core.run_task_text(task())
    assert e.value.code == ErrorCode.HANDOVER_FAILED and "closed on nothing" in e.value.message
    assert ("rose", "gripper_open") not in lab.calls and lab.holding["rose"] and not lab.holding["dummy"]
    ms = motions(lab)
    assert ms.count(("dummy", "gripper_close")) == 2 == 1 + H.HANDOVER_DEFAULTS["regrasp_attempts"]
    assert ms[-4:-2] == [("dummy", "gripper_open"), ("dummy", "handover_retreat")]
    assert set(ms[-2:]) == {("rose", "candle"), ("dummy", "candle")}
    log = core.memory.get("handover/log/0")
    assert [a["check"] for a in log["grasp"]["attempts"]] == ["narrow", "nothing"]
    assert log["error_code"] == int(ErrorCode.HANDOVER_FAILED)


def test_a_reaim_out_of_reach_falls_back_to_the_same_side_nearer_the_giver():
    lab = GraspLab([NARROW, GOOD], unreachable=(-0.019,))
    core = eraser_core(lab)
    log = core.run_task_text(task())["handovers"][0]
    assert ("dummy", "refused") in lab.calls
    s = lab.shifts()
    assert s[0] == pytest.approx(0.019, abs=1e-6) and F + C - 1e-9 <= s[1] < s[0]
    assert [a["check"] for a in log["grasp"]["attempts"]] == ["narrow", "ok"]


def test_the_thesis_rule_keeps_t_tau_and_the_holding_flag_alone():
    lab = GraspLab([NARROW])
    core = eraser_core(lab, {"receiver_grasp": "thesis"})
    log = core.run_task_text(task())["handovers"][0]
    assert lab.shifts() == [pytest.approx(H.HANDOVER_DEFAULTS["tau"], abs=1e-6)]
    assert motions(lab).count(("dummy", "gripper_close")) == 1
    assert log["grasp"]["rule"] == "tau" and log["grasp"]["attempts"][0]["check"] == "unchecked"


def test_a_bad_receiver_grasp_rule_is_a_schema_error_before_anything_moves():
    lab = GraspLab([GOOD])
    core = eraser_core(lab, {"receiver_grasp": "kind"})
    with pytest.raises(RatsError) as e:
        core.run_task_text(task())
    assert e.value.code == ErrorCode.SCHEMA and motions(lab) == []


def test_the_giver_names_what_it_holds_when_the_memory_does_not():
    class NamedLab(GraspLab):
        def send(self, agent, action, params, timeout, cancel):
            out = super().send(agent, action, params, timeout, cancel)
            if action == "arm_base" and agent == "rose":
                out["object"] = "objects/cube"
            return out
    lab = NamedLab([GOOD])
    core = make_core(lab)
    core.memory.set("objects/cube/size", [0.1, 0.018, 0.02])
    log = core.run_task_text(task())["handovers"][0]
    assert log["grasp"]["object"] == "objects/cube"
    assert lab.shifts() == [pytest.approx((F / 2 + 0.05) / 2 + (C - M) / 2, abs=1e-6)]   # its free part's middle
    assert math.isclose(log["grasp"]["attempts"][0]["free"][1], 0.05)
