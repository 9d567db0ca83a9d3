"""Special poses and errors: candle and fold exact, the simplified downward grasp as a special
case, 25 poses like the thesis' appendix B (table), orientation projection, degenerate targets,
bad input -> ValueError."""
import math

import numpy as np
import pytest

import rats_ik
from youbot_lab_description import geometry
from rats_ik_testutil import arm, rot_error  # noqa: F401 (fixture)


def test_candle_is_exact(arm):
    T = arm.fk(arm.candle)
    assert np.array_equal(T[:3, :3], np.eye(3)) or np.abs(T[:3, :3] - np.eye(3)).max() < 1e-15
    assert np.abs(T[:3, 3] - [0.033, 0.0, 0.655]).max() < 1e-15
    sols = arm.ik_all(T)
    assert {c for c, _ in sols} >= {rats_ik.FRONT_ELBOW_UP}
    q = arm.ik(T, rats_ik.FRONT_ELBOW_UP)
    assert np.abs(q - arm.candle).max() < 1e-12
    assert np.allclose(arm.to_candle_zero(arm.candle), 0.0, atol=1e-15)


def test_fold_is_exact(arm):
    fold = arm.fold
    assert np.array_equal(fold, geometry.load()["fold"])
    T = arm.fk(fold)
    sols = arm.ik_all(T)
    best = min(np.abs(q - fold).max() for _, q in sols)
    assert best < 1e-12
    for _, q in sols:
        assert arm.within_limits(q)


def test_own_targets_lie_strictly_inside_the_driver_limits(arm):
    """The driver refuses a setpoint on a limit (SPEC §10): fold and candle keep LIMIT_MARGIN."""
    for q in (arm.fold, arm.candle, rats_ik.FOLD, rats_ik.CANDLE):
        assert np.all(q >= arm.lower + rats_ik.LIMIT_MARGIN) and np.all(q <= arm.upper - rats_ik.LIMIT_MARGIN), q
    # the tick-derived limits, not the rounded table values: j1 > 0.010069207, so 0.0100692 is out
    assert 0.010069207 < arm.lower[0] < 0.0100692073 and not arm.within_limits([0.0100692] + list(arm.fold[1:]))


def test_candle_zero_conventions(arm):
    d = np.array([0.1, 0.2, 0.3, 0.4, 0.5])
    assert np.allclose(arm.to_candle_zero(arm.candle + d), [-0.1, 0.2, 0.3, 0.4, -0.5], atol=1e-15)
    assert np.allclose(arm.from_candle_zero(arm.to_candle_zero(arm.candle + d)), arm.candle + d, atol=1e-15)
    assert np.allclose(rats_ik.to_candle_zero(rats_ik.CANDLE), 0.0)


def wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def test_simplified_downward_grasp_is_a_special_case(arm):
    """Gripper straight down (pitch = pi): theta5 = theta1 - yaw in candle-zero angles."""
    rng = np.random.default_rng(3)
    reached = 0
    for _ in range(3000):  # bounded: about a third of the samples are reachable
        r, phi, z, yaw = rng.uniform(0.12, 0.3), rng.uniform(-2.8, 2.8), rng.uniform(-0.1, 0.08), rng.uniform(-3, 3)
        T = rats_ik.pose(r * math.cos(phi), r * math.sin(phi), z, 0.0, math.pi, yaw)
        sols = arm.ik_all(T)
        for _, q in sols:
            t = arm.to_candle_zero(q)
            assert abs(wrap(t[4] - (t[0] - yaw))) < 1e-9     # the prototype's formula
            assert abs(wrap(t[1] + t[2] + t[3] - math.pi)) < 1e-9  # pitch pi: straight down
            assert np.abs(arm.fk(q) - T).max() < 1e-9
        reached += bool(sols)
        if reached >= 300:
            break
    assert reached >= 300


# 25 poses like the thesis' appendix B: Dummy grasping around its table, [x, y, z] (m) in
# arm_link_0, approach pitch from the vertical (rad, pi = straight down), gripper turn about the
# approach (rad). The orientation lies in the arm plane, so the pose can be taken exactly.
APPENDIX_B_LIKE = [
    (0.20, 0.00, 0.05, math.pi, 0.0), (0.25, 0.00, 0.02, math.pi, 0.5), (0.30, 0.00, 0.05, 2.6, 0.0),
    (0.15, 0.10, 0.00, math.pi, -0.3), (0.20, -0.10, 0.02, math.pi, 1.2), (0.22, 0.15, 0.10, 2.4, 0.0),
    (0.18, -0.18, 0.08, 2.8, 0.7), (0.10, 0.20, 0.05, math.pi, 0.0), (0.00, 0.25, 0.05, math.pi, 1.57),
    (0.00, -0.25, 0.10, 2.7, -1.0), (0.30, 0.10, 0.20, 2.0, 0.0), (0.25, -0.15, 0.25, 1.8, 0.2),
    (0.35, 0.00, 0.15, 1.9, 0.0), (0.20, 0.00, 0.40, 1.0, 0.0), (0.10, 0.10, 0.45, 0.6, 0.4),
    (0.15, 0.00, 0.25, 2.0, 0.0), (0.25, 0.05, 0.00, 2.9, 0.3), (0.28, -0.05, -0.02, 3.0, -0.4),
    (0.12, -0.12, 0.15, 2.2, 0.9), (-0.20, 0.05, 0.10, 2.8, 0.0), (0.17, 0.17, 0.05, math.pi, -0.5),
    (0.05, 0.30, 0.10, 2.6, 0.0), (0.30, 0.15, 0.05, 2.7, 0.1), (0.16, 0.02, 0.18, 2.3, -0.2),
    (0.33, -0.08, 0.08, 2.3, 0.0),
]


def appendix_pose(x, y, z, pitch, turn):
    T = np.eye(4)
    yaw = math.atan2(y, x)
    T[:3, :3] = rats_ik.pose(0, 0, 0, 0, 0, yaw)[:3, :3] @ rats_ik.pose(0, 0, 0, 0, pitch, 0)[:3, :3] @ \
        rats_ik.pose(0, 0, 0, 0, 0, turn)[:3, :3]
    T[:3, 3] = (x, y, z)
    return T


def test_appendix_b_like_poses_table(arm, capsys):
    rows = []
    worst_mm = worst_deg = 0.0
    for i, (x, y, z, pitch, turn) in enumerate(APPENDIX_B_LIKE, 1):
        T = appendix_pose(x, y, z, pitch, turn)
        sol = arm.ik_nearest(T, arm.candle)  # the thesis went there from candle
        assert sol is not None, "pose %d unreachable" % i
        config, q = sol
        dp, dr = rats_ik.pose_error(T, arm.fk(q))
        mm, deg = np.abs(dp) * 1000.0, np.abs(np.degrees(dr))
        worst_mm, worst_deg = max(worst_mm, mm.max()), max(worst_deg, deg.max())
        xyzrpy = rats_ik.pose_to_xyzrpy(T)
        rows.append("%2d  %6.3f %6.3f %6.3f  %7.1f %6.1f %7.1f  %-16s  %8.1e %8.1e %8.1e  %8.1e %8.1e %8.1e"
                    % ((i,) + tuple(xyzrpy[:3]) + tuple(np.degrees(xyzrpy[3:])) + (config,) + tuple(mm) + tuple(deg)))
    with capsys.disabled():
        print("\n25 appendix-B-like poses (thesis on hardware: mean 1.57 mm / 0.34 deg, max 3.78 mm / 0.66 deg)")
        print(" #      x      y      z     roll  pitch     yaw  config            dx mm    dy mm    dz mm"
              "   rx deg   ry deg   rz deg")
        print("\n".join(rows))
        print("worst: %.2e mm, %.2e deg (requirement: 5 mm / 1 deg per axis)" % (worst_mm, worst_deg))
    assert worst_mm < 1e-6 and worst_deg < 1e-6  # far below 5 mm / 1 deg


def test_orientation_out_of_the_arm_plane_is_projected(arm):
    rng = np.random.default_rng(9)
    checked = 0
    for _ in range(400):
        x, y, z = rng.uniform(0.1, 0.3), rng.uniform(-0.2, 0.2), rng.uniform(0.0, 0.3)
        T = rats_ik.pose(x, y, z, *rng.uniform(-math.pi, math.pi, 3))
        P = arm.project(T)
        n = np.array([-math.sin(math.atan2(y, x)), math.cos(math.atan2(y, x)), 0.0])
        a = T[:3, 2]
        assert abs(P[:3, 2] @ n) < 1e-12                        # projected approach lies in the plane
        assert np.array_equal(P[:3, 3], T[:3, 3])               # position untouched
        expected = math.asin(min(1.0, abs(a @ n)))              # minimal rotation: the out-of-plane angle
        assert abs(rot_error(P[:3, :3], T[:3, :3]) - expected) < 1e-9
        for _, q in arm.ik_all(T):
            F = arm.fk(q)
            assert np.abs(F[:3, 3] - T[:3, 3]).max() < 1e-9
            assert rot_error(F[:3, :3], P[:3, :3]) < 1e-9
            checked += 1
    assert checked > 50


def test_approach_normal_to_the_arm_plane_is_unreachable_orientation(arm):
    T = rats_ik.pose(0.25, 0.0, 0.10, -math.pi / 2, 0.0, 0.0)  # approach along +y at a point on x
    assert np.allclose(T[:3, 2], [0, 1, 0])
    assert arm.ik(T, rats_ik.FRONT_ELBOW_UP) is None
    q, reason = arm.ik_status(T, rats_ik.BACK_ELBOW_DOWN)
    assert q is None and reason == rats_ik.UNREACHABLE_ORIENTATION
    assert arm.ik_all(T) == [] and arm.project(T) is None
    with pytest.raises(rats_ik.UnreachableError, match="unreachable orientation") as err:
        arm.plan(arm.candle, [arm.fk(arm.candle), T])
    assert err.value.index == 1 and err.value.reason == rats_ik.UNREACHABLE_ORIENTATION


def test_on_the_axis_the_approach_picks_the_plane(arm):
    """Tool point on the j1 axis with a tilted approach: the plane (j1) follows the approach."""
    j2x, a2, a3 = (arm.params[k] for k in ("j2_x", "a2", "a3"))
    l45 = arm.params["d5"] + arm.params["tool_z"]
    t1, t2, t3, t5 = 0.7, -0.5, 1.2, 0.3
    alpha = math.asin(-(j2x + a2 * math.sin(t2) + a3 * math.sin(t2 + t3)) / l45)
    q = arm.from_candle_zero([t1, t2, t3, alpha - t2 - t3, t5])
    assert arm.within_limits(q)
    T = arm.fk(q)
    assert np.abs(T[:2, 3]).max() < 1e-15
    psi = math.atan2(T[1, 2], T[0, 2])  # horizontal direction of the approach
    sols = arm.ik_all(T)
    assert min(np.abs(s - q).max() for _, s in sols) < 1e-9
    for config, s in sols:
        assert np.abs(arm.fk(s) - T).max() < 1e-9
        expected = psi if config.startswith("front") else psi + math.pi
        assert abs((arm.to_candle_zero(s)[0] - expected + math.pi) % (2 * math.pi) - math.pi) < 1e-9


def test_out_of_reach_is_none_and_batch_rows_are_nan(arm):
    far = rats_ik.pose(0.8, 0.0, 0.1, 0.0, math.pi, 0.0)
    assert arm.ik(far, rats_ik.FRONT_ELBOW_UP) is None
    assert arm.ik_status(far, rats_ik.FRONT_ELBOW_UP)[1] == rats_ik.OUT_OF_REACH
    assert arm.ik_all(far) == []
    Ts = np.stack([arm.fk(arm.candle), far])
    q, status = arm.ik_batch(Ts, rats_ik.FRONT_ELBOW_UP, return_status=True)
    assert np.allclose(q[0], arm.candle) and np.isnan(q[1]).all()
    assert [rats_ik.STATUSES[s] for s in status] == [rats_ik.OK, rats_ik.OUT_OF_REACH]


def test_joint_limit_branch_reports_joint_limits(arm):
    # behind the robot (phi = pi): the front branch would need theta1 = pi, beyond j1's range
    T = arm.fk(arm.from_candle_zero([0.0, -0.8, -0.6, -0.5, 0.0]))
    assert T[0, 3] < -0.2 and abs(T[1, 3]) < 1e-12
    q, reason = arm.ik_status(T, rats_ik.FRONT_ELBOW_UP)
    assert q is None and reason == rats_ik.JOINT_LIMITS
    assert arm.ik(T, rats_ik.BACK_ELBOW_UP) is not None


GOOD_T = np.eye(4)
GOOD_T[:3, 3] = (0.2, 0.0, 0.1)


def _bad(**kw):
    T = GOOD_T.copy()
    for k, v in kw.items():
        T[tuple(int(c) for c in k[1:])] = v
    return T


@pytest.mark.parametrize("T, match", [
    (np.eye(3), "4x4"), (np.eye(4)[None], "4x4"), ([1, 2, 3, 4], "4x4"), ("pose", "4x4"),
    (_bad(m00=float("nan")), "NaN"), (_bad(m03=float("inf")), "NaN"),
    (_bad(m00=2.0), "not orthonormal"), (_bad(m01=0.1), "not orthonormal"), (_bad(m22=-1.0), "not orthonormal"),
    (_bad(m30=0.5), "last row"),
])
def test_bad_pose_raises_value_error(arm, T, match):
    for call in (lambda: arm.ik(T, rats_ik.FRONT_ELBOW_UP), lambda: arm.ik_all(T), lambda: arm.project(T),
                 lambda: arm.plan(arm.candle, [T]) if np.shape(T) == (4, 4) else arm.ik(T, "front_elbow_up")):
        with pytest.raises(ValueError, match=match):
            call()


@pytest.mark.parametrize("q, match", [
    ([0.1, 0.2, 0.3, 0.4], "5 joint angles"), (np.zeros((5, 1)), "5 joint angles"),
    ([0.1, float("nan"), 0, 0, 0], "NaN"), ("abcde", "5 joint angles"),
])
def test_bad_joint_vector_raises_value_error(arm, q, match):
    with pytest.raises(ValueError, match=match):
        arm.fk(q)
    with pytest.raises(ValueError, match=match):
        arm.plan(q, [GOOD_T])


def test_other_bad_input(arm):
    with pytest.raises(ValueError, match="config must be one of"):
        arm.ik(GOOD_T, "sideways")
    with pytest.raises(ValueError, match=r"\(N, 5\)"):
        arm.fk_batch(np.zeros((3, 4)))
    with pytest.raises(ValueError, match=r"q\[2\] contains NaN"):
        arm.fk_batch(np.vstack([arm.candle, arm.candle, [np.nan] * 5]))
    with pytest.raises(ValueError, match=r"\(N, 4, 4\)"):
        arm.ik_batch(np.zeros((3, 4)), rats_ik.FRONT_ELBOW_UP)
    with pytest.raises(ValueError, match=r"poses\[1\].*not orthonormal"):
        arm.ik_batch(np.stack([GOOD_T, _bad(m11=3.0)]), rats_ik.FRONT_ELBOW_UP)
    with pytest.raises(ValueError, match="q_current"):
        arm.ik(GOOD_T, rats_ik.FRONT_ELBOW_UP, q_current=[1, 2])
    # after bad input the module still works
    assert arm.ik(arm.fk(arm.candle), rats_ik.FRONT_ELBOW_UP) is not None


def test_module_level_api_uses_the_default_arm():
    T = rats_ik.fk(rats_ik.CANDLE)
    assert np.allclose(rats_ik.ik(T, rats_ik.FRONT_ELBOW_UP), rats_ik.CANDLE)
    assert rats_ik.ik_all(T)[0][0] == rats_ik.FRONT_ELBOW_UP
    assert rats_ik.config_of(rats_ik.CANDLE) == rats_ik.FRONT_ELBOW_UP
    assert rats_ik.CONFIGS == ("front_elbow_up", "front_elbow_down", "back_elbow_up", "back_elbow_down")
    assert rats_ik.within_limits(rats_ik.FOLD) and not rats_ik.within_limits(np.zeros(5))
    assert np.allclose(rats_ik.pose(*rats_ik.pose_to_xyzrpy(rats_ik.pose(0.1, 0.2, 0.3, 0.4, 0.5, 0.6))),
                       rats_ik.pose(0.1, 0.2, 0.3, 0.4, 0.5, 0.6))
