"""Linear Cartesian motion (5 mm steps, KDL interpolation) and the path graph (cheapest chain by
sum dq^2 through the pose x configuration graph, SPEC §6)."""
import itertools
import math

import numpy as np
import pytest

import rats_ik
from youbot_lab_description import geometry
from rats_ik_testutil import arm, rot_error  # noqa: F401 (fixture)

DOWN = math.pi  # pitch of a straight-down approach


def test_four_centimetre_approach_is_eight_steps_of_5_mm(arm):
    above = rats_ik.pose(0.20, 0.04, 0.07, 0.0, DOWN, 0.3)
    grasp = rats_ik.pose(0.20, 0.04, 0.03, 0.0, DOWN, 0.3)
    path = rats_ik.linear_path(above, grasp)
    assert path.shape == (8, 4, 4)
    steps = np.linalg.norm(np.diff(np.vstack([above[None, :3, 3], path[:, :3, 3]]), axis=0), axis=1)
    assert np.allclose(steps, 0.005, atol=1e-12)
    assert np.abs(path[-1] - grasp).max() < 1e-15
    assert all(rot_error(P[:3, :3], grasp[:3, :3]) < 1e-12 for P in path)
    assert np.allclose(path[:, :2, 3], [0.20, 0.04])  # on the straight line
    qs, configs = arm.plan(arm.ik(above, rats_ik.FRONT_ELBOW_UP), path, return_configs=True)
    assert qs.shape == (8, 5) and set(configs) == {rats_ik.FRONT_ELBOW_UP}
    for q, P in zip(qs, path):
        assert np.abs(arm.fk(q) - P).max() < 1e-9


def test_uneven_length_and_rotation_steps(arm):
    a = rats_ik.pose(0.2, 0.0, 0.1, 0.0, DOWN, 0.0)
    b = rats_ik.pose(0.2, 0.0, 0.058, 0.0, DOWN, 0.0)  # 4.2 cm -> 9 equal steps <= 5 mm
    path = arm.linear_path(a, b)
    steps = np.linalg.norm(np.diff(np.vstack([a[None, :3, 3], path[:, :3, 3]]), axis=0), axis=1)
    assert len(path) == 9 and np.allclose(steps, 0.042 / 9) and steps.max() <= 0.005
    turn = rats_ik.pose(0.2, 0.0, 0.1, 0.0, DOWN, 0.5)  # pure rotation of 0.5 rad
    path = arm.linear_path(a, turn, angle_step=0.05)
    assert len(path) == 10
    angles = [rot_error(a[:3, :3], P[:3, :3]) for P in path]
    assert np.allclose(np.diff([0.0] + angles), 0.05, atol=1e-9)
    assert np.allclose(path[:, :3, 3], a[:3, 3])
    assert arm.linear_path(a, a).shape == (1, 4, 4)  # no motion: just the target
    with pytest.raises(ValueError, match="step"):
        arm.linear_path(a, b, step=0.0)
    with pytest.raises(ValueError, match="T_to"):
        arm.linear_path(a, np.zeros((4, 4)))


def brute_force(arm, q_start, poses):
    """Cheapest configuration sequence by enumerating every combination."""
    options = [arm.ik_all(P) for P in poses]
    best = (math.inf, None)
    for combo in itertools.product(*options):
        qs = [q_start] + [q for _, q in combo]
        cost = sum(float(np.sum((b - a) ** 2)) for a, b in zip(qs, qs[1:]))
        if cost < best[0]:
            best = (cost, [c for c, _ in combo])
    return best


def arc(radius, z, phis, pitch=DOWN, turn=0.0):
    """Poses on a circle around the j1 axis, approach in the arm plane at `pitch` from the vertical,
    gripper turned by `turn` about the approach. (With turn = pi/2 both the front and the back
    branch keep j5 inside its limits: the back branch needs theta5 = turn + pi.)"""
    return np.array([rats_ik.pose(0, 0, 0, 0, 0, p) @ rats_ik.pose(radius, 0, z, 0, pitch, 0)
                     @ rats_ik.pose(0, 0, 0, 0, 0, turn) for p in phis])


@pytest.mark.parametrize("start_config", [rats_ik.FRONT_ELBOW_UP, rats_ik.BACK_ELBOW_UP])
def test_plan_keeps_the_configuration_when_it_can(arm, start_config):
    poses = arc(0.25, 0.10, np.linspace(1.0, 2.0, 7), pitch=2.4, turn=math.pi / 2)
    assert all(len(arm.ik_all(P)) >= 2 for P in poses)  # there is a choice at every pose
    q_start = arm.ik(poses[0], start_config)
    assert q_start is not None
    qs, configs = arm.plan(q_start, poses, return_configs=True)
    assert configs == [start_config] * 7
    cost, best = brute_force(arm, q_start, poses)
    assert best == configs
    assert np.abs(qs[0] - q_start).max() < 1e-12  # the first pose is where we are: no motion


def test_plan_switches_the_cheapest_way_when_it_must(arm):
    """Around the back of the robot j1 runs out of range in front (theta1 <= 2.94 rad): the
    plan must switch to the back configuration, once, where it is cheapest."""
    phis = np.linspace(2.3, 3.3, 6)
    poses = arc(0.25, 0.10, phis, pitch=2.4, turn=math.pi / 2)
    front_ok = [any(c.startswith("front") for c, _ in arm.ik_all(P)) for P in poses]
    assert front_ok[0] and not front_ok[-1]  # the front branch really becomes impossible
    q_start = arm.ik(poses[0], rats_ik.FRONT_ELBOW_UP)
    qs, configs = arm.plan(q_start, poses, return_configs=True)
    cost, best = brute_force(arm, q_start, poses)
    assert configs == best
    switches = sum(a != b for a, b in zip(configs, configs[1:]))
    assert switches == 1 and configs[0].startswith("front") and configs[-1].startswith("back")
    total = sum(float(np.sum((b - a) ** 2)) for a, b in zip(np.vstack([q_start, qs]), np.vstack([q_start, qs])[1:]))
    assert total == pytest.approx(cost, rel=1e-12)
    for q, P in zip(qs, poses):
        assert arm.within_limits(q) and np.abs(arm.fk(q) - P).max() < 1e-9


def test_plan_names_the_first_unreachable_pose(arm):
    poses = list(arc(0.2, 0.03, [0.0, 0.1, 0.2]))
    poses.insert(2, rats_ik.pose(0.9, 0.0, 0.1, 0.0, DOWN, 0.0))
    poses.append(rats_ik.pose(1.0, 0.0, 0.1))
    with pytest.raises(rats_ik.UnreachableError, match="pose 2 is unreachable: out of reach") as err:
        arm.plan(arm.candle, poses)
    assert err.value.index == 2 and err.value.reason == rats_ik.OUT_OF_REACH
    assert np.array_equal(err.value.pose, poses[2])


def test_plan_of_one_pose_and_nearest(arm):
    T = rats_ik.pose(0.2, 0.1, 0.05, 0.0, DOWN, 0.0)
    q = arm.plan(arm.candle, T)
    config, q_near = arm.ik_nearest(T, arm.candle)
    assert q.shape == (1, 5) and np.allclose(q[0], q_near)
    assert all(np.sum((q_near - arm.candle) ** 2) <= np.sum((s - arm.candle) ** 2) + 1e-12 for _, s in arm.ik_all(T))


def test_symmetric_gripper_lets_the_plan_turn_the_fingers(arm):
    """Behind the robot only the back branch has j1 in range, and it needs theta5 = turn + pi,
    beyond j5's range for turn = 0: unreachable as given, reachable with the fingers swapped."""
    T = arc(0.25, 0.10, [3.1], pitch=2.4, turn=0.0)[0]
    assert arm.ik_all(T) == []
    with pytest.raises(rats_ik.UnreachableError, match="pose 0 is unreachable: outside the joint limits"):
        arm.plan(arm.candle, [T])
    p = arm.plan(arm.candle, [T], symmetric_gripper=True, details=True)
    assert p.flipped == [True] and p.configs[0].startswith("back")
    assert np.abs(arm.fk(p.q[0]) - rats_ik.flip_gripper(T)).max() < 1e-9
    assert p.cost == pytest.approx(float(np.sum((p.q[0] - arm.candle) ** 2)))
    # where the pose itself is fine, the symmetric plan is never more expensive
    poses = arc(0.25, 0.10, np.linspace(1.0, 2.0, 5), pitch=2.4, turn=math.pi / 2)
    plain = arm.plan(arm.candle, poses, details=True)
    sym = arm.plan(arm.candle, poses, symmetric_gripper=True, details=True)
    assert sym.cost <= plain.cost + 1e-12 and plain.flipped == [False] * 5


def test_empty_plan_and_batch_candle_zero(arm):
    assert arm.plan(arm.candle, []).shape == (0, 5)
    Q = np.vstack([arm.candle, arm.fold])
    assert np.allclose(arm.from_candle_zero(arm.to_candle_zero(Q)), Q)
    assert rats_ik.VELOCITY_LIMIT == geometry.load()["velocity_limit"]
    with pytest.raises(ValueError, match="5 joint angles"):
        arm.to_candle_zero([1, 2, 3])
