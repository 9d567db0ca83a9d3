"""10 000 random joint vectors inside the limits plus near-singular ones: ik_all(fk(q)) contains q
(1e-6 rad), every returned solution reproduces the pose (1e-6 m, 1e-6 rad) and is inside the
limits. cos(theta3) is clamped only where rounding pushes it outside [-1, 1]."""
import math

import numpy as np
import pytest

import rats_ik
from rats_ik_testutil import arm, random_q, rot_error  # noqa: F401 (fixture)

POS_TOL = 1e-6
ROT_TOL = 1e-6
Q_TOL = 1e-6


def _params(arm):
    p = arm.params
    return p["j2_x"], p["a2"], p["a3"], p["d5"] + p["tool_z"]


def stretched_samples(arm, rng, n):
    """theta3 at or within 1e-5 rad of zero (the stretched elbow: cos theta3 -> 1)."""
    q = random_q(rng, n, arm)
    t3 = rng.choice([0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-7, -1e-7, 1e-5, -1e-5], size=n)
    q[:, 2] = arm.candle[2] + t3
    return q


def on_axis_samples(arm, rng, n, offset=0.0, vertical=False):
    """Tool point on (or `offset` m from) the j1 axis; with `vertical`, approach along z as well."""
    j2x, a2, a3, l45 = _params(arm)
    out = []
    while len(out) < n:
        q = random_q(rng, 1, arm)[0]
        t = arm.to_candle_zero(q)
        if vertical:
            s23 = (offset - j2x - a2 * math.sin(t[1])) / a3
            if abs(s23) > 1:
                continue
            t23 = rng.choice([math.asin(s23), math.pi - math.asin(s23)])
            t[2] = t23 - t[1]
            t[3] = -t23
        else:
            s = (offset - j2x - a2 * math.sin(t[1]) - a3 * math.sin(t[1] + t[2])) / l45
            if abs(s) > 1:
                continue
            alpha = rng.choice([math.asin(s), math.pi - math.asin(s)])
            t[3] = alpha - t[1] - t[2]
        t = (t + math.pi) % (2 * math.pi) - math.pi
        q = arm.from_candle_zero(t)
        for _ in range(2):  # candle-zero wrap may leave a joint outside: shift by 2 pi if that helps
            q = np.where(q < arm.lower, q + 2 * math.pi, q)
            q = np.where(q > arm.upper, q - 2 * math.pi, q)
        if arm.within_limits(q):
            out.append(q)
    return np.array(out)


def limit_samples(arm, rng, n):
    """Some joints exactly at a limit."""
    q = random_q(rng, n, arm)
    mask = rng.random((n, 5)) < 0.3
    at = np.where(rng.random((n, 5)) < 0.5, arm.lower, arm.upper)
    return np.where(mask, at, q)


def pitch_samples(arm, rng, n):
    """Approach exactly horizontal or straight down/up (alpha = +-pi/2, pi, 0)."""
    q = random_q(rng, n, arm)
    t = np.array([arm.to_candle_zero(x) for x in q])
    alpha = rng.choice([0.0, math.pi / 2, -math.pi / 2, math.pi], size=n)
    t[:, 3] = alpha - t[:, 1] - t[:, 2]
    t[:, 3] = (t[:, 3] + math.pi) % (2 * math.pi) - math.pi
    q = np.array([arm.from_candle_zero(x) for x in t])
    return q[[arm.within_limits(x) for x in q]]


def check_round_trip(arm, qs, q_current=False):
    """Returns (worst position error, worst rotation error, worst distance of q to the nearest solution)."""
    Ts = arm.fk_batch(qs)
    if q_current:
        sols = np.full((len(qs), 4, 5), np.nan)
        for i, (T, q) in enumerate(zip(Ts, qs)):
            for config, s in arm.ik_all(T, q):
                sols[i, rats_ik.CONFIGS.index(config)] = s
    else:
        sols, _ = arm.ik_all_batch(Ts)
    valid = ~np.isnan(sols[..., 0])
    assert valid.any(axis=1).all(), "a pose of the arm got no solution at all"
    S = sols[valid]
    assert (S >= arm.lower).all() and (S <= arm.upper).all(), "a solution outside the joint limits"
    T_target = np.broadcast_to(Ts[:, None], (len(qs), 4, 4, 4))[valid]
    T_sol = arm.fk_batch(S)
    pos = np.linalg.norm(T_sol[:, :3, 3] - T_target[:, :3, 3], axis=1).max()
    rot = rot_error(T_sol[:, :3, :3], T_target[:, :3, :3]).max()
    dist = np.where(valid, np.abs(sols - qs[:, None]).max(axis=2), np.inf).min(axis=1)
    return pos, rot, dist


def test_ten_thousand_random_joint_vectors(arm):
    rng = np.random.default_rng(2026)
    qs = random_q(rng, 10000, arm)
    pos, rot, dist = check_round_trip(arm, qs)
    print("\n10 000 random q: worst pose error %.2e m / %.2e rad, worst |q - nearest solution| %.2e rad"
          % (pos, rot, dist.max()))
    assert pos < POS_TOL and rot < ROT_TOL
    assert dist.max() < Q_TOL, "q not among its solutions: %s" % qs[dist.argmax()]


KINDS = ["stretched", "on_axis", "near_axis_1e-8", "near_axis_1e-5", "limits", "pitch"]


@pytest.mark.parametrize("kind", KINDS)
def test_near_singular_joint_vectors(arm, kind):
    rng = np.random.default_rng(100 + KINDS.index(kind))
    qs = {
        "stretched": lambda: stretched_samples(arm, rng, 500),
        "on_axis": lambda: on_axis_samples(arm, rng, 200),
        "near_axis_1e-8": lambda: on_axis_samples(arm, rng, 200, offset=1e-8),
        "near_axis_1e-5": lambda: on_axis_samples(arm, rng, 200, offset=1e-5),
        "limits": lambda: limit_samples(arm, rng, 500),
        "pitch": lambda: pitch_samples(arm, rng, 500),
    }[kind]()
    assert len(qs) > 50
    pos, rot, dist = check_round_trip(arm, qs)
    assert pos < POS_TOL and rot < ROT_TOL, (pos, rot)
    assert dist.max() < Q_TOL, qs[dist.argmax()]


def test_on_axis_with_vertical_approach_keeps_current_j1(arm):
    rng = np.random.default_rng(5)
    qs = on_axis_samples(arm, rng, 100, vertical=True)
    Ts = arm.fk_batch(qs)
    assert np.abs(Ts[:, :2, 3]).max() < 1e-12 and np.allclose(Ts[:, 2, 2], 1.0)
    pos, rot, dist = check_round_trip(arm, qs, q_current=True)
    assert pos < POS_TOL and rot < ROT_TOL and dist.max() < Q_TOL
    # from any other current j1 the solutions keep that j1 and still reach the pose
    q_now = arm.candle.copy()
    q_now[0] = 1.0
    sols = arm.ik_all(Ts[0], q_now)
    front = [q for c, q in sols if c.startswith("front")]
    assert front and all(abs(q[0] - 1.0) < 1e-12 for q in front)
    for _, q in sols:
        assert np.abs(arm.fk(q) - Ts[0]).max() < 1e-9


def test_branch_labels_round_trip(arm):
    """ik(fk(q), config_of(q)) == q: the configuration names are consistent both ways."""
    rng = np.random.default_rng(7)
    for q in random_q(rng, 1000, arm):
        back = arm.ik(arm.fk(q), arm.config_of(q))
        assert back is not None and np.abs(back - q).max() < Q_TOL


def test_no_clamp_near_the_stretched_arm(arm):
    """Targets with cos(theta3) in (0.9999, 1]: the thesis' clamp at 0.9999 would miss them by
    micrometres to millimetres; only rounding is clamped here, so they are reproduced to 1e-9."""
    j2x, a2, a3, l45 = _params(arm)
    q0 = arm.candle.copy()
    q0[1] += 0.6  # lean forward
    for c3 in [1.0, 1 - 1e-16, 1 - 1e-12, 1 - 1e-8, 1 - 1e-6, 0.99995, 0.99991]:
        q = q0.copy()
        q[2] = arm.candle[2] + math.acos(c3)
        T = arm.fk(q)
        sol = arm.ik(T, rats_ik.FRONT_ELBOW_UP)
        assert sol is not None
        assert np.abs(arm.fk(sol) - T).max() < 1e-9, c3
    # the clamp would have cost this much at the stretched arm (wrist distance, m)
    clamp_cost = (a2 + a3) - math.sqrt(a2 ** 2 + a3 ** 2 + 2 * a2 * a3 * 0.9999)
    assert clamp_cost > 1e-6
    # a target 1 um beyond the stretched arm is out of reach, not clamped onto the boundary
    q = q0.copy()
    T = arm.fk(q)
    t = arm.to_candle_zero(q)
    direction = np.array([math.sin(t[1]) * math.cos(t[0]), math.sin(t[1]) * math.sin(t[0]), math.cos(t[1])])
    T_far = T.copy()
    T_far[:3, 3] += 1e-6 * direction
    q_far, reason = arm.ik_status(T_far, rats_ik.FRONT_ELBOW_UP)
    assert q_far is None and reason == rats_ik.OUT_OF_REACH
