"""One arm in the pybullet lab without ROS (lab_sim.arm): joint speed, motors off, the mount,
the fingers' hard stops, grasping and its contact gate."""
import math

import numpy as np
import pytest

from lab_sim import scripted
from lab_sim_testutil import GRASP_Z, arm_q, grip, move, move_until_reached, world  # noqa: F401 (fixture)


def test_arm_follows_at_most_half_pi_per_second(world):
    w = world
    q0 = arm_q(w, "dummy")
    target = {"arm_joint_1": q0[0] + 1.5}
    w.arms["dummy"].command_positions(target)
    w.step(int(0.5 / w.dt))
    moved = arm_q(w, "dummy")[0] - q0[0]
    assert 0.5 < moved <= math.pi / 2 * 0.5 + 0.02      # smooth, speed-limited, not teleported
    w.step(int(1.5 / w.dt))
    assert arm_q(w, "dummy")[0] == pytest.approx(q0[0] + 1.5, abs=0.01)


def test_motors_off_arm_sags(world):
    w = world
    geo = w.geometry
    bent = dict(zip(w.arms["dummy"].names, geo["candle"]))
    bent["arm_joint_2"] = geo["candle"][1] + 0.6
    move(w, "dummy", bent, 3.5)
    held = arm_q(w, "dummy")
    w.step(int(0.5 / w.dt))
    assert np.abs(arm_q(w, "dummy")[:5] - held[:5]).max() < 0.01   # motors on: holds
    w.arms["dummy"].set_motors(False)
    w.step(int(1.0 / w.dt))
    sagged = arm_q(w, "dummy")
    assert np.abs(sagged[:5] - held[:5]).max() > 0.1
    w.arms["dummy"].set_motors(True)     # on again: holds where it is
    q1 = arm_q(w, "dummy")
    w.step(int(0.5 / w.dt))
    assert np.abs(arm_q(w, "dummy")[:5] - q1[:5]).max() < 0.05


def test_mounted_arm_does_not_collide_with_its_mount(world):
    """Regression: Dummy's arm_link_1 sat 12 mm inside the table top; the contact made Dummy's
    joints hold with steady errors (j4 up to 14 mrad) and its fingers run away (-0.58 m)."""
    import pybullet as pb
    w = world
    q = [1.0, 1.0, -1.0, 1.0, 1.0]
    reading = move_until_reached(w, "dummy", q, 20.0)   # with the contact it never got there
    assert np.abs(reading[:5] - q).max() < 1e-3, reading
    assert np.all(reading[5:] >= -1e-6) and np.all(reading[5:] <= 0.0115 + 1e-6), reading
    for pose in (q, w.geometry["candle"], w.geometry["fold"]):
        move_until_reached(w, "dummy", pose, 4.0)
        assert not pb.getContactPoints(w.body("dummy"), w.body("table"), physicsClientId=w.client), pose


def test_fingers_stay_within_travel_whatever_pushes_them(world):
    """300 N on each finger, outwards then inwards: the sim's hard stops keep 0..0.0115 m."""
    import pybullet as pb
    w = world
    arm, body, c = w.arms["rose"], w.body("rose"), w.client
    seen = []
    for k in range(500):
        for sign, i in zip((1.0, -1.0), arm.fidx):
            ls = pb.getLinkState(body, i, physicsClientId=c)
            axis = np.array(pb.getMatrixFromQuaternion(ls[1])).reshape(3, 3)[:, 1]
            force = 300.0 * sign * (1 if k < 250 else -1) * axis
            pb.applyExternalForce(body, i, force.tolist(), ls[0], pb.WORLD_FRAME, physicsClientId=c)
        w.step(1)
        seen.extend(arm_q(w, "rose")[5:])
    assert min(seen) >= -1e-6 and max(seen) <= 0.0115 + 1e-6, (min(seen), max(seen))


def _grasp_at(w, ox, oy, oyaw, close=True, turn=0.0, low=GRASP_Z, on_closed=None):
    """Straight down over (ox, oy), fingers across the object (turned by `turn` about the
    vertical), to tool height `low`, close, lift to 0.15 m."""
    arm, geo = w.arms["rose"], w.geometry
    move(w, "rose", dict(zip(arm.names, geo["candle"])), 2.5)
    t0 = w.link_pose("rose", "arm_link_0")

    def at(z):
        q = scripted.down_ik(geo, scripted.to_frame(t0, [ox, oy, z]), yaw=oyaw - math.pi + turn)
        assert q is not None
        return q
    grip(w, "rose", 0.0115, 0.7)
    move(w, "rose", at(0.06), 2.5)
    for z in np.linspace(0.06, low, 12):
        move(w, "rose", at(z), 0.1)
    w.step(50)
    if close:
        grip(w, "rose", 0.0, 1.0)
    if on_closed is not None:
        on_closed()
    for z in np.linspace(low, 0.15, 20):
        move(w, "rose", at(z), 0.1)
    w.step(100)
    return at


def test_grasp_lifts_and_opening_drops(world):
    w = world
    ox, oy, oyaw = 1.21, 1.18, 0.3
    assert w.place_object(ox, oy, oyaw)[0]
    w.step(50)
    at = _grasp_at(w, ox, oy, oyaw)
    pos, _ = w.object_pose()
    assert pos[2] > 0.12, pos                  # lifted with the gripper
    assert w.holding("rose")
    fingers = arm_q(w, "rose")[5:]
    assert np.all(fingers > 0.006) and np.all(fingers < 0.0125)   # stopped on the 18 mm object
    grip(w, "rose", 0.0115, 0.8)
    w.step(int(0.5 / w.dt))
    pos, _ = w.object_pose()
    assert pos[2] < 0.02, pos                  # dropped to the floor
    assert w.arms["rose"].constraint is None


def test_missed_grasp_fails_visibly(world):
    w = world
    ox, oy, oyaw = 1.21, 1.18, 0.3
    assert w.place_object(ox + 0.06, oy, oyaw)[0]     # object is not where the gripper goes
    w.step(50)
    _grasp_at(w, ox, oy, oyaw)
    pos, _ = w.object_pose()
    assert pos[2] < 0.02
    assert np.all(arm_q(w, "rose")[5:] < 0.001)          # fingers closed on nothing
    assert not w.holding("rose") and w.arms["rose"].constraint is None


@pytest.mark.parametrize("turn", [math.pi / 2, 0.8])
def test_grasp_gate_a_fingertip_on_top_or_an_edge_lifts_nothing(world, turn):
    """Fingers along the 60 mm axis (turn pi/2) or across a corner (0.8 rad): the open gripper
    cannot straddle the object, so the fingertips come down on its top face and edges and
    close there. Both fingers touch the object, but not on opposite side faces: the assist stays
    off and friction alone lifts nothing (the old "both fingers touch" gate lifted it to 0.14 m)."""
    w = world
    ox, oy, oyaw = 1.21, 1.18, 0.3
    assert w.place_object(ox, oy, oyaw)[0]
    w.step(50)
    touched = []
    _grasp_at(w, ox, oy, oyaw, turn=turn, low=0.009,
              on_closed=lambda: touched.append(any(w.arms["rose"].finger_contacts(w.body("object")))))
    assert touched == [True]                       # the fingertips were on the object
    pos, _ = w.object_pose()
    assert pos[2] < 0.02, pos
    assert w.arms["rose"].constraint is None and not w.holding("rose")



@pytest.mark.parametrize("robot", ["dummy", "rose"])
def test_motors_off_from_a_bent_pose_no_joint_chatters(world, robot):
    """Regression: from (2, 1.2, -2, 1.8, 2) with the motors off the arm lands on the table (Dummy)
    or the floor (Rose); joint 5, its bare 5e-4 kg m^2 wrist, then spun at pybullet's 100 rad/s cap,
    flipping between two angles 0.4 rad apart each step, so a switch-on held it 0.4 rad from where
    it was reported. With the drive trains' inertia it comes to rest, and switch-on holds there."""
    w = world
    arm = w.arms[robot]
    move_until_reached(w, robot, [2.0, 1.2, -2.0, 1.8, 2.0], 6.0)
    arm.set_motors(False)
    fastest = 0.0
    for _ in range(int(3.0 / w.dt)):
        w.step(1)
        fastest = max(fastest, abs(arm.joint_positions()[1][4]))
    assert fastest < 2 * math.pi, fastest                      # the wrist never spins
    readings = []
    for _ in range(10):                                        # the last joint_states a client saw
        w.step(5)
        readings.append(arm_q(w, robot)[:5])
    assert np.ptp(readings, axis=0).max() < 0.01, np.ptp(readings, axis=0)
    arm.set_motors(True)
    w.step(int(0.5 / w.dt))
    assert np.abs(arm_q(w, robot)[:5] - readings[-1]).max() < 0.02


def test_calibrate_turns_every_joint_slowly_to_its_stop_and_releases_it(world):
    w = world
    arm = w.arms["dummy"]
    q0 = [1.0, 1.0, -1.0, 1.0, 1.0]
    move_until_reached(w, "dummy", q0, 4.0)
    arm.calibrate()
    w.step(int(1.0 / w.dt))
    q1 = arm_q(w, "dummy")[:5]
    assert np.all(np.abs(q1 - q0) <= 2 * math.pi / 60 * 1.0 + 0.01)         # 1 rpm at the joint
    ends = np.array([arm.limits[n][0] if abs(arm.limits[n][0]) <= abs(arm.limits[n][1]) else arm.limits[n][1]
                     for n in arm.names])
    assert np.all(np.sign(q1 - q0) == np.sign(ends - q0))                   # towards the folded end
    for _ in range(int(20.0 / w.dt)):
        w.step(1)
        if arm.calibrating is None:
            break
    assert arm.calibrating is None and not arm.motors_on                    # released on the stops
    assert np.abs(arm.setpoint - ends).max() < 1e-9
    assert np.abs(arm_q(w, "dummy")[:5] - ends).max() < 0.05
    arm.calibrate()                                                         # again, from the stops
    arm.command_positions({"arm_joint_1": 2.0})                             # waits for the calibration
    assert arm.mode[0] == "calibrate"
    for _ in range(int(5.0 / w.dt)):
        w.step(1)
        if arm.calibrating is None:
            break
    assert arm.calibrating is None and arm.motors_on                        # then the queued command
    assert arm.mode[0] == "position" and arm.target[0] == 2.0


def test_the_driver_trajectory_controllers_drive_the_arm(world):
    """follow_trajectory as the driver executes a FollowJointTrajectory goal (lab_sim.trajectory):
    a MoveIt-style trajectory (first point = the current state at t = 0) runs one segment late -
    the segment to point 1 starts at 2 s and would last 2 s, the one to point 2 takes over at 3 s -
    and ends on its last point at 3 s + 1 s; then the joints hold (velocity 0)."""
    from lab_sim import trajectory
    w = world
    arm = w.arms["rose"]
    q0 = arm_q(w, "rose")[:5]
    goal = [q0.tolist(), [2.0, 1.0, -1.0, 1.0, 2.0], [2.5, 1.2, -1.5, 1.5, 2.5]]
    times = [0.0, 2.0, 3.0]
    pts = [[(t, q[j], 0.0, 0.0) for t, q in zip(times, goal)] for j in range(5)]
    assert arm.follow_trajectory(pts) == []
    t0 = w.sim_time
    w.step(int(2.98 / w.dt))
    assert arm.trajectory_active()
    mid = arm_q(w, "rose")[:5]
    assert np.abs(mid - (q0 + np.array(goal[1])) / 2).max() < 0.2          # about halfway along segment 1
    while arm.trajectory_active() and w.sim_time - t0 < 6.0:
        w.step(1)
    assert 4.0 <= w.sim_time - t0 <= 4.0 + 2 * w.dt                        # last time 3 s + its 1 s segment
    end = arm_q(w, "rose")[:5]
    assert np.abs(end - goal[2]).max() < 0.1          # no goal tolerance upstream: where the lag left it
    assert arm.mode == ["velocity"] * 5 and not np.any(arm.velocity)
    w.step(int(0.5 / w.dt))
    assert np.abs(arm_q(w, "rose")[:5] - end).max() < 0.01                  # holds
    assert trajectory.check_goal(arm.names, [], arm.names) is None
