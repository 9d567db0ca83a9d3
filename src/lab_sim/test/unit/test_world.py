"""The pybullet lab without ROS: the sensors' contract, the base's wall contact and noise, reset
and place_object, spawns, a handover between the two grippers (the arm itself:
test_arm_sim.py)."""
import math

import numpy as np
import pytest

from lab_sim import scripted
from lab_sim.world import World
from lab_sim_testutil import GRASP_Z, grip, move, world  # noqa: F401 (fixture)


def test_contract_for_sensors(world):
    w = world
    assert isinstance(w.client, int) and "cameras" in w.config and w.sim_time == 0.0
    for name in ("rose", "dummy", "object", "table", "walls", "blue_block"):
        assert isinstance(w.body(name), int)
    with pytest.raises(KeyError):
        w.body("nope")
    assert w.link("rose", "base_footprint") == -1
    assert w.link("rose", "rose/eye_rgb_optical_frame") == w.link("rose", "eye_rgb_optical_frame")
    t = w.link_pose("rose", "base_footprint")
    start = w.config["robots"]["rose"]["base"]
    assert np.allclose(t[:3, 3], start["xyz"], atol=1e-6)
    assert math.atan2(t[1, 0], t[0, 0]) == pytest.approx(math.pi, abs=1e-6) or \
        math.atan2(t[1, 0], t[0, 0]) == pytest.approx(-math.pi, abs=1e-6)
    d = w.link_pose("dummy", "arm_link_0")
    assert np.allclose(d[:3, 3], w.config["robots"]["dummy"]["arm_base"]["xyz"], atol=1e-6)
    hawk = w.link_pose("hawk", "hawk_rgb_optical_frame")
    assert np.allclose(hawk[:3, 3], [2.0, 0.1, 2.2])
    z = hawk[:3, 2]   # optical axis: +y and 62 deg down
    assert z[1] > 0 and math.degrees(math.atan2(-z[2], z[1])) == pytest.approx(62.0, abs=1e-6)
    w.step(10)
    assert w.sim_time == pytest.approx(10 * w.dt)


def test_base_moves_exactly_without_noise_and_stops_at_wall(world):
    w = world
    x0, y0, yaw0 = w.rose_pose()
    w.set_base_command((0.2, 0.0, 0.0))          # forward = towards the east wall (yaw pi)
    w.step(int(2.0 / w.dt))
    x, y, yaw = w.rose_pose()
    assert x == pytest.approx(x0 - 0.4, abs=1e-6) and y == pytest.approx(y0, abs=1e-9)
    ox, oy, _ = w.odom.pose
    assert ox == pytest.approx(0.4, abs=1e-6) and oy == pytest.approx(0.0, abs=1e-9)
    w.step(int(8.0 / w.dt))                      # would end at x = -0.4: hits the wall first
    x, y, _ = w.rose_pose()
    assert 0.295 - 0.01 < x < 0.295 + 0.01        # front of the chassis at the wall
    assert w.base_cmd == (0.0, 0.0, 0.0)
    assert any("contact with walls" in text for _, text in w.events)


def test_noise_on_base_deviates():
    w = World(seed=3, noise=True)
    try:
        x0, y0, _ = w.rose_pose()
        w.set_base_command((0.0, 0.25, 0.0))      # base +y = map -y (yaw pi)
        w.step(int(3.2 / w.dt))
        w.set_base_command((0.0, 0.0, 0.0))
        w.step(5)
        x, y, _ = w.rose_pose()
        true_y = y0 - y
        odo_y = w.odom.pose[1]
        assert odo_y == pytest.approx(0.8, abs=1e-6)
        assert 1.08 < true_y / odo_y < 1.4
    finally:
        w.close()


def test_place_object_validation_and_reset(world):
    w = world
    assert not w.place_object(-1.0, 1.0)[0]
    assert not w.place_object(2.0, 3.5)[0]                 # under the table
    assert not w.place_object(float("nan"), 1.0)[0]
    ok, _ = w.place_object(2.5, 1.5, 0.7)
    assert ok
    w.step(100)
    pos, _ = w.object_pose()
    assert pos[0] == pytest.approx(2.5, abs=1e-3) and pos[2] == pytest.approx(0.006, abs=1e-3)
    w.set_base_command((0.3, 0.0, 0.0))
    w.step(100)
    w.reset(7)
    assert w.rose_pose() == pytest.approx((1.6, 1.2, math.pi))
    pos, _ = w.object_pose()
    assert pos[:2] == pytest.approx(tuple(w.config["object"]["spawn"]["xy"]), abs=1e-6)
    assert w.odom.pose == (0.0, 0.0, 0.0)


def test_random_spawn_is_seeded():
    import copy
    from lab_sim.world import load_config
    cfg = copy.deepcopy(load_config())
    cfg["object"]["spawn"]["mode"] = "random"
    w = World(cfg, seed=11, noise=False)
    try:
        a = w.object_pose()[0]
        w.reset(11)
        b = w.object_pose()[0]
        w.reset(12)
        c = w.object_pose()[0]
        reg = cfg["object"]["spawn"]["region"]
        assert a == pytest.approx(b) and a != pytest.approx(c)
        assert reg["x"][0] <= a[0] <= reg["x"][1] and reg["y"][0] <= a[1] <= reg["y"][1]
    finally:
        w.close()


def test_spawn_pose_override_survives_a_reset():
    w = World(seed=2, noise=False, object_xy=(2.1, 1.9), object_yaw=-1.1)
    try:
        for _ in range(2):
            pos, q = w.object_pose()
            assert pos[:2] == pytest.approx((2.1, 1.9), abs=1e-6)
            assert 2.0 * math.atan2(q[2], q[3]) == pytest.approx(-1.1, abs=1e-6)
            w.reset(5)
    finally:
        w.close()


def test_handover_between_grippers_is_physically_possible():
    """Rose picks the eraser off-centre, holds it out horizontally towards Dummy (tool z along g,
    tool x vertical); Dummy, opposed (its frame = Rose's turned by pi about x) and shifted 30 mm
    along the object's long axis, approaches linearly, closes; Rose opens and retreats: Dummy
    holds the object."""
    import copy
    from youbot_lab_description import urdf
    from lab_sim.world import load_config
    cfg = copy.deepcopy(load_config())
    cfg["robots"]["rose"]["base"] = {"xyz": [2.0, 2.56, 0.0], "yaw": math.pi / 2}
    # long axis along Rose's arm plane: an arm lagging in its plane then slides along the object,
    # never into it (the fingers clear the 18 mm width by only 2.5 mm per side)
    cfg["object"]["spawn"] = {"mode": "fixed", "xy": [2.0, 2.95], "yaw": math.pi / 2}
    w = World(cfg, seed=1, noise=False)
    try:
        geo = w.geometry
        rose, dummy = w.arms["rose"], w.arms["dummy"]
        w.step(50)
        c0 = np.array(w.object_pose()[0])
        t_rose = w.link_pose("rose", "arm_link_0")
        t_dummy = w.link_pose("dummy", "arm_link_0")
        # pick 15 mm off-centre along the tool x axis (= the object's long axis)
        q = scripted.down_ik(geo, scripted.to_frame(t_rose, c0), yaw=0.0)
        x_tool = (t_rose @ urdf.arm_fk(geo, list(q.values())))[:3, 0]
        delta = 0.015

        def pick_at(z):
            p = c0 + delta * x_tool
            p[2] = z
            return scripted.down_ik(geo, scripted.to_frame(t_rose, p), yaw=0.0)
        move(w, "rose", dict(zip(rose.names, geo["candle"])), 2.5)
        grip(w, "rose", 0.0115, 0.7)
        move(w, "rose", pick_at(0.06), 2.5)
        for z in np.linspace(0.06, GRASP_Z, 12):
            move(w, "rose", pick_at(z), 0.1)
        w.step(50)
        grip(w, "rose", 0.0, 1.0)
        for z in np.linspace(GRASP_Z, 0.15, 15):
            move(w, "rose", pick_at(z), 0.1)
        move(w, "rose", dict(zip(rose.names, geo["candle"])), 2.5)
        assert w.holding("rose") and w.object_pose()[0][2] > 0.6

        # handover point on g (x = 2.0), Rose's tool z towards Dummy (+y), tool x down
        y_h, z_h = 3.00, 0.52

        def rose_at(y):
            return scripted.arm_ik(geo, scripted.to_frame(t_rose, [2.0, y, z_h]), math.pi / 2, 0.0)
        move(w, "rose", rose_at(y_h), 3.0)
        c = np.array(w.object_pose()[0])
        t_r = w.link_pose("rose", "arm_tool_link")[:3, 3]
        t_d = 2 * c - t_r                      # mirrored through the object's centre: +30 mm up
        assert t_d[2] - t_r[2] == pytest.approx(2 * delta, abs=0.006)

        def dummy_at(dy):
            return scripted.arm_ik(geo, scripted.to_frame(t_dummy, t_d + [0.0, dy, 0.0]), math.pi / 2, 0.0)
        grip(w, "dummy", 0.0115, 0.7)
        move(w, "dummy", dict(zip(dummy.names, geo["candle"])), 2.5)
        move(w, "dummy", dummy_at(0.04), 3.0)
        for dy in np.linspace(0.04, 0.0, 9):    # linear approach along its z axis (5 mm steps)
            move(w, "dummy", dummy_at(dy), 0.1)
        w.step(50)
        grip(w, "dummy", 0.0, 1.0)
        assert w.holding("dummy") and w.holding("rose")
        grip(w, "rose", 0.0115, 1.0)             # the giver opens ...
        assert rose.constraint is None
        for dy in np.linspace(0.0, -0.04, 9):    # ... and retreats linearly
            move(w, "rose", rose_at(y_h + dy), 0.1)
        for dy in np.linspace(0.0, 0.04, 9):
            move(w, "dummy", dummy_at(dy), 0.1)
        move(w, "dummy", dict(zip(dummy.names, geo["candle"])), 3.0)
        w.step(100)
        pos = np.array(w.object_pose()[0])
        tool = w.link_pose("dummy", "arm_tool_link")[:3, 3]
        assert w.holding("dummy") and not w.holding("rose")
        assert pos[2] > 0.9 and np.linalg.norm(pos - tool) < 0.05
    finally:
        w.close()


def test_rose_is_put_down_by_hand_with_noise_on():
    """Noise on: Rose's true start is the nominal pose plus a seeded placement error (lab.yaml
    robots.rose.placement_error, 2 cm / 2 deg), the same for the same seed at start and reset, other
    for another seed; noise off: exact. The object by hand: a few mm off the mark, seeded; the
    exact placement stays exact."""
    w = World(seed=5, noise=True)
    try:
        nominal = (1.6, 1.2, math.pi)
        first = w.rose_pose()
        err = np.subtract(first, nominal)
        err[2] = (err[2] + math.pi) % (2 * math.pi) - math.pi
        assert 1e-4 < np.hypot(err[0], err[1]) < 0.1 and 1e-4 < abs(err[2]) < math.radians(8)
        w.set_base_command((0.2, 0.0, 0.0))
        w.step(100)
        w.reset(5)
        assert w.rose_pose() == pytest.approx(first, abs=1e-9)
        assert w.odom.pose == (0.0, 0.0, 0.0)
        w.reset(6)
        assert w.rose_pose() != pytest.approx(first, abs=1e-6)
        errs = []
        for seed in range(40):
            w.reset(seed)
            errs.append(np.subtract(w.rose_pose()[:2], nominal[:2]))
        assert np.std(errs) == pytest.approx(0.02, rel=0.35)
        ok, text = w.place_object_by_hand(2.5, 1.5, 0.3)
        assert ok and "by hand" in text and "2.500" in text
        pos, _ = w.object_pose()
        off = math.hypot(pos[0] - 2.5, pos[1] - 1.5)
        assert 1e-5 < off < 0.02
        assert w.place_object(2.5, 1.5, 0.3)[0]
        pos, _ = w.object_pose()
        assert math.hypot(pos[0] - 2.5, pos[1] - 1.5) < 1e-6
        assert not w.place_object_by_hand(float("nan"), 1.0)[0]
        assert not w.place_object_by_hand(-1.0, 1.0)[0]
    finally:
        w.close()
    w = World(seed=5, noise=False)
    try:
        assert w.rose_pose() == pytest.approx((1.6, 1.2, math.pi), abs=1e-9)
        assert w.place_object_by_hand(2.5, 1.5, 0.3)[0]
        pos, _ = w.object_pose()
        assert math.hypot(pos[0] - 2.5, pos[1] - 1.5) < 1e-6
    finally:
        w.close()
