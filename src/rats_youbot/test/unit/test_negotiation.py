"""The handover-point negotiation on a geometric model (rats_ik, no simulator): the lab's
geometry, a far start with a noisy drive, the thesis' run-18 geometry under both rules, and pairs
that can never meet."""
import math

import numpy as np
import pytest

import rats_ik
from rats_youbot import negotiation as N

# the default lab (lab_sim/config/lab.yaml): Dummy's arm base on the table 0.25 m above Rose's
DUMMY = rats_ik.pose(2.0, 3.45, 0.40, 0.0, 0.0, -math.pi / 2)
ROSE_Z = 0.15


def rose_at(d, yaw=math.pi / 2, lateral=0.0):
    """Rose's arm base d m from Dummy's (xy) on the line into the room."""
    return rats_ik.pose(2.0 + lateral, 3.45 - d, ROSE_Z, 0.0, 0.0, yaw)


class Base:
    """A fake mobile base: moves the arm base to the commanded xy with a seeded error (falls
    short along the motion by 3-8 %, a lateral error up to 2 % of the distance), or not at all."""

    def __init__(self, start, seed=1, blocked=False, lateral=0.02):
        self.T = np.array(start, float)
        self.rng = np.random.default_rng(seed)
        self.blocked = blocked
        self.lateral = lateral
        self.drives = []

    def drive(self, x, y, move):
        self.drives.append((x, y, move))
        if self.blocked:
            return
        p = self.T[:2, 3]
        v = np.array([x, y]) - p
        n = np.array([-v[1], v[0]])
        self.T[:2, 3] = p + v * (1.0 - self.rng.uniform(0.03, 0.08)) + n * self.rng.uniform(-self.lateral, self.lateral)

    def localize(self):
        return self.T.copy()


def assert_handover_geometry(res, fixed, mobile, tau=N.NEGOTIATION_DEFAULTS["tau"]):
    Tf, Tm = res["T_fixed"], res["T_mobile"]
    F, M = N.ArmGeometry(fixed), N.ArmGeometry(mobile)
    assert F.reachable_with_standoff(Tf, 0.04)[0] and M.reachable_with_standoff(Tm, 0.04)[0]
    # approach axes opposed, fingers parallel, T_τ along the common x axis
    assert Tf[:3, 2] @ Tm[:3, 2] == pytest.approx(-1.0)
    assert Tf[:3, 1] @ Tm[:3, 1] == pytest.approx(-1.0)
    assert (Tm[:3, 3] - Tf[:3, 3]) == pytest.approx(tau * Tf[:3, 0])
    # x, z in the vertical plane through both bases; the finger axis normal to it
    u = mobile[:2, 3] - fixed[:2, 3]
    n = np.array([-u[1], u[0], 0.0]) / np.linalg.norm(u)
    assert abs(Tf[:3, 2] @ n) < 1e-9 and abs(Tf[:3, 0] @ n) < 1e-9 and abs(abs(Tf[:3, 1] @ n) - 1.0) < 1e-9
    assert abs((Tf[:3, 3] - fixed[:3, 3]) @ n) < 1e-9


@pytest.mark.parametrize("d,yaw", [(0.55, math.pi / 2), (0.7, math.pi), (0.9, math.pi / 2)])
def test_reachable_now_is_accepted_in_round_one_without_driving(d, yaw):
    mobile = rose_at(d, yaw)
    base = Base(mobile)
    res = N.negotiate(DUMMY, mobile, base.drive, base.localize)
    assert res["rounds"] == 1 and base.drives == []
    assert_handover_geometry(res, DUMMY, mobile)
    # Dummy proposes the far end of its reach (more than 0.4 m from its base) and reaches down or level
    assert res["s"] > 0.4 and res["pitch"] >= 0.0


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_far_start_converges_with_a_noisy_drive(seed):
    start = rose_at(1.6, math.pi, lateral=0.05)
    base = Base(start, seed=seed)
    res = N.negotiate(DUMMY, start, base.drive, base.localize)
    assert res["rounds"] <= 3 and len(base.drives) == res["rounds"] - 1
    assert_handover_geometry(res, DUMMY, base.T)       # the reached, localized pose is the fact
    # every drive was towards Dummy along the line, by a step computed from the shortfall
    assert all(move > 0 for _, _, move in base.drives)


def _stretch_q(base, T_map, standoff=0.04, step=0.005):
    """The joints (N, 5) of the linear stand-off stretch to T_map as handover_prepare plans it."""
    T = np.linalg.inv(base) @ T_map
    pre = T.copy()
    pre[:3, 3] -= standoff * T[:3, 2]
    return np.asarray(rats_ik.plan(rats_ik.CANDLE, [pre] + list(rats_ik.linear_path(pre, T, step)),
                                   symmetric_gripper=True))


@pytest.mark.parametrize("d,receiver", [(1.2, "fixed"), (0.7, "mobile"), (0.45, "fixed")])
def test_reach_margin_keeps_both_wrists_inside_the_stretched_arm(d, receiver):
    """The proposal lies inside both arms' workspace by reach_margin: along the whole stand-off
    stretch each wrist stays that far inside a2 + a3, so the 5 mm approach steps are smaller than
    at the edge of Dummy's reach (issue 10: near full reach the joints swept)."""
    stretched = rats_ik.default_arm().params["a2"] + rats_ik.default_arm().params["a3"]
    out = {}
    for margin in (0.0, N.NEGOTIATION_DEFAULTS["reach_margin"]):
        base = Base(rose_at(d, math.pi), lateral=0.0)
        res = N.negotiate(DUMMY, base.T, base.drive, base.localize,
                          config={"reach_margin": margin, "receiver": receiver})
        assert_handover_geometry(res, DUMMY, base.T)
        qs = [_stretch_q(DUMMY, res["T_fixed"]), _stretch_q(base.T, res["T_mobile"])]
        inside = [float(stretched - N.ArmGeometry(b).wrist_reach(q).max()) for b, q in zip((DUMMY, base.T), qs)]
        step = float(np.abs(np.diff(qs[0], axis=0)).max())     # Dummy's largest joint step per 5 mm
        out[margin] = (inside, step, res)
    m = N.NEGOTIATION_DEFAULTS["reach_margin"]
    assert m >= 0.03
    assert min(out[m][0]) >= m - 1e-6                       # both arms, every pose of the stretch
    assert out[0.0][0][0] < m                               # without it Dummy stands near full reach
    assert out[m][1] < out[0.0][1]                          # and its approach steps are larger
    assert out[m][2]["s"] < out[0.0][2]["s"]                # the margin costs Dummy some reach


def test_wrist_reach_is_the_elbow_law_of_cosines():
    g = N.ArmGeometry(DUMMY)
    p = g.arm.params
    assert g.wrist_reach(rats_ik.CANDLE) == pytest.approx(p["a2"] + p["a3"])      # candle: stretched
    q = np.array(rats_ik.CANDLE, float)
    q[2] += math.pi / 2                                                           # elbow at a right angle
    assert g.wrist_reach(q) == pytest.approx(math.hypot(p["a2"], p["a3"]))
    T = rats_ik.fk(rats_ik.CANDLE)
    assert g.reachable(DUMMY @ T)[0] and not g.reachable(DUMMY @ T, reach_margin=0.01)[0]


def _run18(rule):
    """The thesis' run 18: Rose stops too close to Dummy; her corrections run only along her own x
    axis (here: the line) with a tiny error."""
    start = rose_at(0.40, math.pi / 2)
    base = Base(start, seed=18, lateral=0.0)
    try:
        res = N.negotiate(DUMMY, start, base.drive, base.localize, config={"rule": rule})
    except N.NegotiationFailed as e:
        return None, e, base
    return res, None, base


def test_run18_geometry_thesis_rule_oscillates_and_fails_class_2():
    res, err, base = _run18("thesis")
    assert res is None and err.rounds == 10 and len(err.log) == 10
    # halving and backing off by 10 % keeps Rose close to Dummy: never in reach of the proposal
    dists = [r["distance"] for r in err.log]
    assert max(dists) < 0.6 and not any(r["accept"] for r in err.log)
    assert any(r["move"] < 0 for r in err.log) and any(r["move"] > 0 for r in err.log)


def test_run18_geometry_ours_meets_within_three_rounds():
    res, err, base = _run18("ours")
    assert err is None, err
    assert res["rounds"] <= 3
    assert_handover_geometry(res, DUMMY, base.T)


class TableBase(Base):
    """A base that cannot stand nearer than ``nearest`` m (arm bases, xy) to Dummy - the table:
    such a target is refused and nothing moves, as move_base's footprint check does."""

    def __init__(self, start, nearest, **kw):
        super().__init__(start, **kw)
        self.nearest = nearest

    def drive(self, x, y, move):
        if np.hypot(x - DUMMY[0, 3], y - DUMMY[1, 3]) < self.nearest:
            self.drives.append((x, y, move, "refused"))
            return {"refused": "the footprint meets the table"}
        super().drive(x, y, move)
        return {"moved": True}


def test_thesis_rule_halves_a_far_start_and_logs_every_round():
    """6.6: a rejected proposal halves the distance (along g, xy only); each round's proposal,
    answer, drive target and reached pose are in the log."""
    start = rose_at(1.4, math.pi)
    base = Base(start, seed=3, lateral=0.0)
    res = N.negotiate(DUMMY, start, base.drive, base.localize, config={"rule": "thesis"})
    log = res["log"]
    assert log[0]["reason"].startswith("unreachable; halve") and log[0]["move"] == pytest.approx(0.7, abs=1e-3)
    assert log[0]["target_xy"] == pytest.approx([2.0, 3.45 - 0.7], abs=1e-3)
    for a, b in zip(log, log[1:]):          # the reached, localized pose is the next round's fact
        assert a["reached_xy"] == b["mobile_xy"] and a["reached_distance"] == pytest.approx(b["distance"], abs=1e-4)
    assert log[-1]["accept"] and "reached_xy" not in log[-1]


def test_thesis_rule_backs_off_when_the_halving_is_refused_instead_of_repeating_it():
    """A halving onto the table is refused (nothing moves): Rose may not stand that near Dummy (6.6),
    so she backs off by 10 % of the distance - never the same refused proposal ten times over."""
    start = rose_at(0.9, math.pi)
    base = TableBase(start, nearest=0.6, seed=4, lateral=0.0)
    try:
        res = N.negotiate(DUMMY, start, base.drive, base.localize, config={"rule": "thesis"})
        log = res["log"]
    except N.NegotiationFailed as e:
        log = e.log
    refused = [r for r in log if r.get("refused")]
    assert refused, log
    for r in refused:
        assert r["move"] == pytest.approx(-0.1 * r["distance"], abs=1e-3) and "back off" in r["reason"]
        assert r["reached_distance"] > r["distance"]            # she did move away
    dists = [r["distance"] for r in log]
    assert all(abs(a - b) > 1e-3 for a, b in zip(dists, dists[1:]))   # every round starts from a new fact


def test_a_pair_that_can_never_meet_fails_class_2_at_once():
    high = rats_ik.pose(2.0, 3.45, 2.0, 0.0, 0.0, -math.pi / 2)    # Dummy 1.85 m above Rose
    base = Base(rose_at(0.7))
    with pytest.raises(N.NegotiationFailed) as e:
        N.negotiate(high, base.T, base.drive, base.localize)
    assert e.value.rounds <= 10 and base.drives == []
    assert "no handover pose" in e.value.message


def test_a_base_that_cannot_get_there_fails_class_2_within_ten_rounds():
    base = Base(rose_at(1.8, math.pi), blocked=True)
    with pytest.raises(N.NegotiationFailed) as e:
        N.negotiate(DUMMY, base.T, base.drive, base.localize)
    assert e.value.rounds == 10 and len(base.drives) == 10


def test_without_a_drive_an_unreachable_proposal_fails():
    with pytest.raises(N.NegotiationFailed) as e:
        N.negotiate(DUMMY, rose_at(1.8))
    assert e.value.rounds == 1


def test_bad_input():
    with pytest.raises(ValueError):
        N.negotiate(DUMMY, rose_at(0.7), config={"rule": "halve"})
    with pytest.raises(ValueError):
        N.negotiate(DUMMY, DUMMY)


def test_opposed_is_a_half_turn_about_x_plus_tau():
    T = rats_ik.pose(0.3, 0.1, 0.5, 0.2, 0.4, -0.3)
    O = N.opposed(T, 0.03)
    assert O[:3, 0] == pytest.approx(T[:3, 0]) and O[:3, 2] == pytest.approx(-T[:3, 2])
    assert O[:3, 3] == pytest.approx(T[:3, 3] + 0.03 * T[:3, 0])
    assert N.opposed(O, -0.03) == pytest.approx(T)
