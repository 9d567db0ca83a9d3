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

