"""The arm watcher and gripper watcher with a fake arm and fake time (no ROS, no master)."""
import math

import numpy as np
import pytest

import rats_ik
from rats_youbot import arm as A
from rats_youbot.testing import FakeArm, FakeClock

Q1 = np.array([2.0, 1.0, -2.0, 1.5, 2.0])


def make(q=None, config=None, rate=1.0):
    clock = FakeClock(rate=rate)
    fake = FakeArm(clock, q=q)
    w = A.ArmWatcher(fake.send_arm, fake.joints, clock, rats_ik.LOWER, rats_ik.UPPER, config)
    return clock, fake, w


def test_converges_within_both_tolerances():
    clock, fake, w = make()
    t0 = clock.now()
    r = w.move(Q1)
    assert r.reached and r.reason == A.REACHED and r.resends == 0
    assert np.max(np.abs(r.q - Q1)) <= 0.01 and np.sum((r.q - Q1) ** 2) <= 1e-4
    assert len(fake.arm_commands) == 1
    # at π/2 rad/s the largest joint (j3, 2.03 rad) needs ~1.3 s of motion time
    expected = np.max(np.abs(Q1 - rats_ik.FOLD)) / (math.pi / 2)
    assert expected - 0.05 < clock.now() - t0 < expected + 0.2 + 0.1   # + settle_time


def test_partial_tolerance_every_joint_close_but_sum_too_big():
    # each joint 0.009 rad off (≤ 0.01) but Σ Δq² = 4e-4 > 1e-4: not reached; it stalls there
    clock, fake, w = make(config={"max_resends": 1})
    fake.offset = np.full(5, 0.009)
    r = w.move(Q1)
    assert not r.reached and r.reason == A.STALLED
    assert r.max_error <= 0.01 and r.sum_sq > 1e-4
    # one joint 0.009 off, the rest exact: Σ = 8.1e-5 ≤ 1e-4 → reached
    clock, fake, w = make()
    fake.offset = np.array([0.009, 0, 0, 0, 0])
    assert w.move(Q1).reached
    # one joint 0.011 off (Σ = 1.21e-4): not reached
    clock, fake, w = make(config={"max_resends": 0})
    fake.offset = np.array([0.0, 0.011, 0, 0, 0])
    assert not w.move(Q1).reached
    assert A.within(Q1 + [0.0099, 0, 0, 0, 0], Q1, 0.01, 1e-4)
    assert not A.within(Q1 + [0.0101, 0, 0, 0, 0], Q1, 0.01, 1e-4)


def test_resends_the_same_command_when_stalled():
    clock, fake, w = make()
    fake.drop_commands = 2            # the first two commands are lost: the arm never starts
    r = w.move(Q1)
    assert r.reached and r.resends == 2
    assert len(fake.arm_commands) == 3
    assert all(np.array_equal(c, Q1) for c in fake.arm_commands)


def test_resend_after_a_blocked_joint():
    clock, fake, w = make()
    fake.block(2, until_resends=1)    # j3 stuck until the command is sent once more
    r = w.move(Q1)
    assert r.reached and r.resends == 1


def test_resend_is_the_same_target():
    # an arm that settles 0.014 rad short on j4 stalls: the re-sends repeat the target unchanged
    clock, fake, w = make()
    fake.offset = np.array([0, -0.008, 0, -0.014, 0])
    r = w.move(Q1)
    assert not r.reached and r.reason == A.STALLED and r.resends == 5
    assert all(np.array_equal(c, Q1) for c in fake.arm_commands)
    with pytest.raises(ValueError, match="unknown"):
        make(config={"correct_droop": True})


def test_settle_time_ignores_a_swing_through_the_target():
    # readings that pass through the tolerance band for less than settle_time are not "reached"
    clock = FakeClock()
    seq = {"n": 0}

    def joints():
        seq["n"] += 1
        d = 0.0 if seq["n"] % 20 < 10 else 0.05    # inside 0.1 s, outside 0.1 s, ...
        return Q1 + [d, 0, 0, 0, 0], clock.wall()
    w = A.ArmWatcher(lambda q: None, joints, clock, rats_ik.LOWER, rats_ik.UPPER, {"max_resends": 0})
    r = w.move(Q1)
    assert not r.reached
    w = A.ArmWatcher(lambda q: None, joints, clock, rats_ik.LOWER, rats_ik.UPPER, {"settle_time": 0.0})
    assert w.move(Q1).reached
    # the per-motion override (a waypoint the arm passes): the default watcher, settle=0
    w = A.ArmWatcher(lambda q: None, joints, clock, rats_ik.LOWER, rats_ik.UPPER, {"max_resends": 0})
    assert w.move(Q1, settle=0.0).reached and not w.move(Q1).reached


def test_stall_gives_up_after_max_resends():
    clock, fake, w = make()
    fake.frozen = True
    t0 = clock.now()
    r = w.move(Q1)
    assert not r.reached and r.reason == A.STALLED
    assert r.resends == 5 and len(fake.arm_commands) == 6
    # every re-send waited 0.5 s of motion time without motion
    assert 6 * 0.5 - 0.05 <= clock.now() - t0 <= 6 * 0.5 + 0.1


def test_times_out_slow_arm():
    # an arm at 1/10 of the velocity limit moves all the time (never stalls) but is too slow
    clock, fake, w = make()
    fake.velocity = math.pi / 20
    dq = np.max(np.abs(Q1 - rats_ik.FOLD))
    expected = 2 * dq / (math.pi / 2) + 5.0
    assert A.motion_timeout(rats_ik.FOLD, Q1) == pytest.approx(expected)
    t0 = clock.now()
    r = w.move(Q1)
    assert not r.reached and r.reason == A.TIMEOUT
    assert expected <= clock.now() - t0 <= expected + 0.05


def test_timeout_parameters():
    assert A.motion_timeout([0] * 5, [1, 0, 0, 0, 0], {"timeout_factor": 3, "timeout_margin": 1,
                                                        "velocity": 1.0}) == pytest.approx(4.0)
    with pytest.raises(ValueError, match="unknown"):
        A.ArmWatcher(lambda q: None, lambda: None, config={"tolerence": 1})


@pytest.mark.parametrize("bad,word", [
    ([6.0, 1.0, -2.0, 1.5, 2.0], "arm_joint_1"),
    ([2.0, 1.0, 0.5, 1.5, 2.0], "arm_joint_3"),
    ([2.0, 1.0, -2.0, 1.5, float("nan")], "NaN"),
    ([2.0, 1.0], "5 numbers"),
])
def test_refuses_beyond_limits_before_sending(bad, word):
    clock, fake, w = make()
    with pytest.raises(A.LimitError, match=word):
        w.move(bad)
    assert fake.arm_commands == []


def test_limits_are_the_driver_limits_and_strict():
    assert np.allclose(rats_ik.LOWER, [0.0100692, 0.0100692, -5.02655, 0.0221239, 0.110619], atol=1e-5)
    assert np.allclose(rats_ik.UPPER, [5.84014, 2.61799, -0.015708, 3.4292, 5.64159], atol=1e-5)
    A.check_arm_limits(rats_ik.CANDLE, rats_ik.LOWER, rats_ik.UPPER)
    A.check_arm_limits(rats_ik.FOLD, rats_ik.LOWER, rats_ik.UPPER)
    for bad in (rats_ik.LOWER, rats_ik.UPPER, rats_ik.LOWER - 1e-6,     # on a limit: the driver refuses it
                [0.0100692, 0.011, -0.016, 0.023, 0.111]):              # the rounded table value of j1
        with pytest.raises(A.LimitError):
            A.check_arm_limits(bad, rats_ik.LOWER, rats_ik.UPPER)
    inside = A.clip_inside(rats_ik.LOWER - 1.0, rats_ik.LOWER, rats_ik.UPPER)
    assert np.all(inside > rats_ik.LOWER) and np.allclose(inside, rats_ik.LOWER + rats_ik.LIMIT_MARGIN)
    A.check_arm_limits(inside, rats_ik.LOWER, rats_ik.UPPER)


def test_wall_clock_bound_when_sim_is_slow():
    # motion time runs at 1/100 of wall time: the wall bound (3 × timeout + 5 s) ends the wait
    clock, fake, w = make(rate=0.01)
    w0 = clock.wall()
    r = w.move(Q1)
    assert r.reason == A.WALL_TIMEOUT
    bound = 3 * A.motion_timeout(rats_ik.FOLD, Q1) + 5
    assert bound <= clock.wall() - w0 <= bound + 0.05


def test_dead_clock_and_dead_driver():
    clock, fake, w = make(rate=0.0)        # /clock stopped
    w0 = clock.wall()
    r = w.move(Q1)
    assert r.reason == A.CLOCK_STOPPED and clock.wall() - w0 <= 5.1
    clock, fake, w = make()
    fake.silent = True                      # no joint states at all
    r = w.move(Q1)
    assert r.reason == A.NO_STATE and r.q is None


def test_cancel_holds_the_arm():
    clock, fake, w = make()
    n = []
    r = w.move(Q1, cancel=lambda: len(n) > 20, progress=lambda f, q: n.append(f))
    assert r.reason == A.CANCELED and not r.reached
    assert 0 < n[-1] < 1 and n == sorted(n)
    assert not np.allclose(fake.arm_commands[-1], Q1)   # the last command = hold where it is
    assert np.allclose(fake.arm_commands[-1], r.q)


def test_brics_messages():
    m = A.arm_command(rats_ik.CANDLE)
    assert [p.joint_uri for p in m.positions] == ["arm_joint_%d" % i for i in range(1, 6)]
    assert {p.unit for p in m.positions} == {"rad"}
    assert [p.value for p in m.positions] == pytest.approx(list(rats_ik.CANDLE))
    g = A.gripper_command(0.0115, 0.002)
    assert [(p.joint_uri, p.unit, p.value) for p in g.positions] == [
        ("gripper_finger_joint_l", "m", 0.0115), ("gripper_finger_joint_r", "m", 0.002)]
    q, f = A.split_joint_state(list(A.ARM_JOINTS) + list(A.FINGERS), [1, 2, 3, 4, 5, 0.01, 0.011])
    assert q.tolist() == [1, 2, 3, 4, 5] and f.tolist() == [0.01, 0.011]
    assert A.split_joint_state(["wheel"], [1.0]) == (None, None)


def test_gripper_open_close_and_stop_on_object():
    clock = FakeClock()
    fake = FakeArm(clock)
    g = A.GripperWatcher(fake.send_gripper, fake.fingers, clock)
    r = g.move(A.GRIPPER_MAX)
    assert r.reached and fake.gripper_commands[-1] == (0.0115, 0.0115)
    assert not g.holding(r.q)
    fake.object_width = 0.018
    r = g.move(A.GRIPPER_MIN)
    assert r.reason == A.STOPPED and fake.gripper_commands[-1] == (0.0, 0.0)
    assert g.holding(r.q) and np.sum(r.q) == pytest.approx(0.018, abs=0.001)
    g.move(A.GRIPPER_MAX)
    fake.object_width = None
    r = g.move(A.GRIPPER_MIN)
    assert r.reached and not g.holding(r.q)
    n = len(fake.gripper_commands)
    with pytest.raises(A.LimitError, match="gripper_finger_joint_l"):
        g.move(0.02)
    assert len(fake.gripper_commands) == n


def test_gripper_that_has_not_started_moving_is_sent_again_not_stopped():
    # the first joint states after a command can lag behind it (a loaded machine) or the command
    # is lost: fingers that never moved are not "stopped on the object" after stall_time
    clock = FakeClock()
    fake = FakeArm(clock)
    g = A.GripperWatcher(fake.send_gripper, fake.fingers, clock)
    fake.drop_gripper_commands = 2
    r = g.move(A.GRIPPER_MAX)
    assert r.reached and r.resends == 2 and len(fake.gripper_commands) == 3
    assert set(fake.gripper_commands) == {(0.0115, 0.0115)}
    # fingers already standing on the object do not move: stopped after start_time, not at once
    fake.object_width = 0.018
    g.move(A.GRIPPER_MIN)
    t0 = clock.now()
    r = g.move(A.GRIPPER_MIN)
    assert r.reason == A.STOPPED and g.holding(r.q)
    assert A.GRIPPER_DEFAULTS["start_time"] <= clock.now() - t0 < A.GRIPPER_DEFAULTS["start_time"] + 0.1
    # once they moved, stall_time stops them (on the object) as before
    g.move(A.GRIPPER_MAX)
    t0 = clock.now()
    r = g.move(A.GRIPPER_MIN)
    assert r.reason == A.STOPPED and r.resends == 0


def test_finger_travel_and_joint_speed_are_the_geometry_files():
    from youbot_lab_description import geometry
    assert (A.GRIPPER_MIN, A.GRIPPER_MAX) == geometry.gripper_travel() == (0.0, 0.0115)
    assert A.VELOCITY_LIMIT == geometry.velocity_limit() == pytest.approx(math.pi / 2)
