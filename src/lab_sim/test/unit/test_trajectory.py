"""lab_sim.trajectory without ROS or pybullet: the youBot driver's goal checks, its per-joint
trajectory controller (segment timing, quintics, the first trajectory's dummy start at 0, the end,
cancel) and its PID, against youbot_driver's JointTrajectoryController / PidController."""
import math
from collections import namedtuple

import pytest

from lab_sim import trajectory as T

P = namedtuple("P", "positions velocities accelerations time_from_start")
ARM = ["arm_joint_%d" % i for i in range(1, 6)]


def point(q, t):
    return P(list(q), [0.0] * 5, [0.0] * 5, t)


def test_goal_checks_as_upstream():
    pts = [point([1, 1, -1, 1, 1], 1.0)]
    assert T.check_goal(ARM, pts, ARM) is None
    assert T.check_goal(list(reversed(ARM)), pts, ARM) is None          # names in any order
    assert "4 joint names" in T.check_goal(ARM[:4], pts, ARM)
    assert "arm_joint_5 is missing" in T.check_goal(ARM[:4] + ["arm_joint_6"], pts, ARM)
    bad = P([1.0] * 5, [0.0] * 5, [], 1.0)                                # accelerations missing
    assert "malformed" in T.check_goal(ARM, [bad], ARM)
    assert T.check_goal(ARM, [], ARM) is None                            # no points: accepted upstream


def test_goal_points_take_positions_in_index_order():
    pts = T.goal_points([point([1, 2, 3, 4, 5], 0.5), point([6, 7, 8, 9, 10], 1.0)])
    assert pts[0] == [(0.5, 1.0, 0.0, 0.0), (1.0, 6.0, 0.0, 0.0)] and pts[4][1][1] == 10.0


def test_quintic_meets_its_end_conditions():
    c = T.quintic(0.2, 0.1, -0.3, 1.4, -0.2, 0.5, 1.7)
    assert T.sample(c, 1.7, 0.0) == pytest.approx((0.2, 0.1, -0.3))
    assert T.sample(c, 1.7, 1.7) == pytest.approx((1.4, -0.2, 0.5))
    assert T.sample(c, 1.7, 5.0) == pytest.approx((1.4, 0.0, 0.0))      # held, velocity 0 past the end
    assert T.quintic(0, 0, 0, 2.0, 0.3, 0.4, 0.0) == [2.0, 0.3, 0.2, 0, 0, 0]


def test_segments_are_timed_one_segment_late_and_start_from_the_dummy_at_zero():
    c = T.JointTrajectoryController(now=0.0)
    c.set_trajectory(10.0, [(0.5, 1.5, 0.0, 0.0), (1.0, 2.0, 0.0, 0.0)], now=10.0)
    dummy, s0, s1 = c.segments
    assert (dummy.start, dummy.duration) == (0.0, 0.0)
    assert (s0.start, s0.duration) == (10.5, 0.5) and (s1.start, s1.duration) == (11.0, 0.5)
    assert T.sample(s0.coef, s0.duration, 0.0)[0] == 0.0                # from angle 0, not from the joint
    # before the first segment starts the target is the dummy's 0: the joint at 1 is pulled down
    assert c.update(10.2, 1.0, 0.0) < 0.0
    assert c.active and c.update(11.6, 2.0, 0.0) == 0.0 and not c.active   # ended: velocity 0
    assert c.update(11.7, 2.0, 0.0) is None


def test_a_second_trajectory_starts_where_the_first_ended_and_cancel_stops_at_once():
    c = T.JointTrajectoryController(now=0.0)
    c.set_trajectory(0.0, [(0.0, 1.0, 0.0, 0.0), (1.0, 1.2, 0.0, 0.0)], now=0.0)
    while c.update(3.0, 1.2, 0.0) is not None and c.active:
        pass
    c.set_trajectory(5.0, [(1.0, 0.4, 0.0, 0.0)], now=5.0)
    last = c.segments[-1]
    assert T.sample(last.coef, last.duration, 0.0)[0] == pytest.approx(1.2)
    assert c.update(5.5, 1.2, 0.0) == pytest.approx(0.0, abs=1e-9)       # still on the held end segment
    c.cancel(6.2)
    assert c.update(6.3, 0.9, 0.4) == 0.0 and not c.active


def test_pid_is_upstreams():
    """cmd = -(P e + I (dt_ms (e + e_last))), the "integral" clamped; dt 0 or NaN: 0."""
    pid = T.Pid(20.0, 1.0, 0.0, 1000.0, -1000.0)
    assert pid.update(0.1, 0.0, 0.001) == pytest.approx(-(2.0 + 0.1))
    assert pid.update(0.1, 0.0, 0.001) == pytest.approx(-(2.0 + 0.2))
    assert pid.update(math.nan, 0.0, 0.001) == 0.0 and pid.update(0.1, 0.0, 0.0) == 0.0
    clamp = T.Pid(0.0, 1.0, 0.0, 1000.0, -1000.0)
    assert clamp.update(1e6, 0.0, 0.001) == -1000.0
