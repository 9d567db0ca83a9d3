"""Hokuyo URG-04LX: scan geometry, exact ranges to known walls, recesses, self-hits, noise band."""
import math

import numpy as np
import pybullet as p
import pytest

from lab_sim.sensors import laser, noise
from lab_sim.sensors import testing as st

CFG = laser.laser_config({"fov_deg": 240.0, "steps": 682, "angle_increment_deg": 360.0 / 1024,
                          "range_min": 0.02, "range_max": 4.0, "rate_hz": 10.0})
ORIGIN = np.array([2.5, 1.5, 0.2])
YAW = 0.3


@pytest.fixture(scope="module")
def room():
    client = p.connect(p.DIRECT)
    st.build_room(client)
    yield client
    p.disconnect(physicsClientId=client)


def rect_hits(origin, yaw, cfg, size=(5.0, 4.0)):
    """Per beam: direction (dx, dy) and the distances to the x and y walls of the rectangle room
    (inner faces x = 0, x = size_x, y = 0, y = size_y)."""
    a = yaw + laser.scan_angles(cfg)
    dx, dy = np.cos(a), np.sin(a)
    with np.errstate(divide="ignore"):
        tx = np.where(dx > 0, (size[0] - origin[0]) / dx, np.where(dx < 0, -origin[0] / dx, np.inf))
        ty = np.where(dy > 0, (size[1] - origin[1]) / dy, np.where(dy < 0, -origin[1] / dy, np.inf))
    return dx, dy, tx, ty


def expected_ranges(origin, yaw, cfg, size=(5.0, 4.0)):
    """Ray/rectangle distances."""
    _, _, tx, ty = rect_hits(origin, yaw, cfg, size)
    r = np.minimum(tx, ty)
    return np.where(r <= cfg["range_max"], r, np.inf)


def test_hokuyo_geometry():
    inc = 2 * math.pi / 1024
    assert CFG["steps"] == 682
    assert CFG["angle_increment"] == pytest.approx(inc)
    assert CFG["angle_min"] == pytest.approx(-681 / 2 * inc)
    assert CFG["angle_max"] == pytest.approx(681 / 2 * inc)
    assert math.degrees(CFG["angle_max"] - CFG["angle_min"]) == pytest.approx(239.4, abs=0.1)
    n = int(round((CFG["angle_max"] - CFG["angle_min"]) / CFG["angle_increment"])) + 1
    assert n == 682 == len(laser.scan_angles(CFG))
    assert CFG["scan_time"] == pytest.approx(0.1)
    import rospy
    msg = laser.to_scan_msg(np.ones(682), CFG, "rose/laser_link", rospy.Time(3))
    assert msg.header.frame_id == "rose/laser_link" and len(msg.ranges) == 682
    assert (msg.range_min, msg.range_max) == (0.02, 4.0)
    assert msg.angle_min + 681 * msg.angle_increment == pytest.approx(msg.angle_max)


def test_bad_config_is_a_clear_error():
    with pytest.raises(ValueError, match="range_min < range_max"):
        laser.laser_config({"range_min": 5.0, "range_max": 4.0})
    with pytest.raises(ValueError, match="360"):
        laser.laser_config({"steps": 2000})
    with pytest.raises(ValueError, match="4x4"):
        laser.scan(0, np.eye(3), CFG)


def test_ranges_to_known_walls_exact(room):
    r = laser.scan(room, st.pose(ORIGIN, YAW), CFG)
    ref = expected_ranges(ORIGIN, YAW, CFG)
    assert r.shape == (682,) and r.dtype == np.float32
    assert np.array_equal(np.isinf(r), np.isinf(ref))
    fin = np.isfinite(ref)
    assert fin.sum() > 400
    assert np.max(np.abs(r[fin] - ref[fin])) <= 1e-3


def test_sees_both_walls_from_roses_start():
    """Rose at (1.6, 1.2) facing the east wall (yaw = pi): the east wall (x = 0) straight ahead
    and the north wall (y = 0) on her right are both inside the 240 deg."""
    client = p.connect(p.DIRECT)
    try:
        st.build_room(client)
        o = np.array([1.6 - 0.25, 1.2, 0.2])          # laser at the front of the base
        r = laser.scan(client, st.pose(o, math.pi), CFG)
        a = laser.scan_angles(CFG)
        ahead = r[np.argmin(np.abs(a))]
        left = r[np.argmin(np.abs(a - math.pi / 2))]    # facing -x, left is map -y
        right = r[np.argmin(np.abs(a + math.pi / 2))]   # and right is map +y
        assert ahead == pytest.approx(o[0], abs=1e-3)       # the east wall, x = 0
        assert left == pytest.approx(o[1], abs=1e-3)        # the north wall, y = 0
        assert right == pytest.approx(4.0 - o[1], abs=1e-3)  # the south wall, y = 4
    finally:
        p.disconnect(physicsClientId=client)


def test_window_recess_is_seen_as_it_is():
    client = p.connect(p.DIRECT)
    try:
        # north wall with a 1 m wide, 0.15 m deep niche at x in [1, 2]
        st.add_box(client, [0.5, -0.05, 0.5], [0.5, 0.05, 0.5])
        st.add_box(client, [3.5, -0.05, 0.5], [1.5, 0.05, 0.5])
        st.add_box(client, [1.5, -0.15 - 0.05, 0.5], [0.5, 0.05, 0.5])
        o = np.array([1.5, 1.0, 0.2])
        r = laser.scan(client, st.pose(o, -math.pi / 2), CFG)    # looking at the wall (-y)
        a = laser.scan_angles(CFG)
        wa = -math.pi / 2 + a                                  # beam angles in map
        x_hit = o[0] + r * np.cos(wa)
        y_hit = o[1] + r * np.sin(wa)
        fin = np.isfinite(r) & (np.abs(a) < 1.0)
        in_niche = fin & (x_hit > 1.05) & (x_hit < 1.95)
        on_wall = fin & ((x_hit < 0.95) | (x_hit > 2.05))
        assert in_niche.sum() > 50 and on_wall.sum() > 50
        assert np.allclose(y_hit[in_niche], -0.15, atol=1e-3)
        assert np.allclose(y_hit[on_wall], 0.0, atol=1e-3)
    finally:
        p.disconnect(physicsClientId=client)


def test_own_robot_is_looked_through(room):
    robot = st.add_box(room, [ORIGIN[0] - 0.3, ORIGIN[1], 0.2], [0.25, 0.2, 0.2])
    try:
        T = st.pose(ORIGIN, math.pi / 2)           # the box is on the laser's left
        clear = laser.scan(room, T, CFG, ignore_bodies=[robot])
        pair = laser.scan(room, T, CFG, ignore_bodies=[(robot, -1)])
        blocked = laser.scan(room, T, CFG)
        ref = expected_ranges(ORIGIN, math.pi / 2, CFG)
        fin = np.isfinite(ref)
        assert np.max(np.abs(clear[fin] - ref[fin])) <= 1e-3
        assert np.array_equal(clear, pair)
        assert np.sum(blocked < clear - 0.5) > 50
    finally:
        p.removeBody(robot, physicsClientId=room)


RANGE_ONLY = {"scan_bias_sigma": 0.0, "incidence_k": 0.0, "mixed_prob": 0.0}


def expected_cos_incidence(origin, yaw, cfg, size=(5.0, 4.0)):
    """|cos| between each beam and the normal of the wall it hits in the rectangle room."""
    dx, dy, tx, ty = rect_hits(origin, yaw, cfg, size)
    return np.where(tx < ty, np.abs(dx), np.abs(dy))


def test_noise_band_and_exactness_when_off(room):
    T = st.pose(ORIGIN, YAW)
    exact = laser.scan(room, T, CFG).astype(np.float64)
    off = laser.scan(room, T, CFG, np.random.default_rng(3), noise.laser_config(False))
    assert np.array_equal(off, exact.astype(np.float32))
    cfg = noise.laser_config(RANGE_ONLY)
    rng = np.random.default_rng(11)
    fin = np.isfinite(exact)
    rel = []
    for _ in range(30):
        r = laser.scan(room, T, CFG, rng, cfg).astype(np.float64)
        assert np.array_equal(np.isfinite(r), fin)
        rel.append((r[fin] - exact[fin]) / exact[fin])
    rel = np.concatenate(rel)
    assert np.max(np.abs(rel)) <= 0.03 + 1e-6          # clipped at 3 %
    assert np.std(rel) == pytest.approx(0.01, rel=0.05)  # sigma = 1 % of the range
    assert abs(np.mean(rel)) < 5e-4                    # no constant bias unless configured
    biased = laser.scan(room, T, CFG, rng, noise.laser_config(dict(RANGE_ONLY, bias=0.05, sigma_rel=0.0)))
    assert np.allclose(biased[fin], exact[fin] + 0.05, atol=1e-5)


def test_per_scan_bias(room):
    T = st.pose(ORIGIN, YAW)
    exact = laser.scan(room, T, CFG).astype(np.float64)
    fin = np.isfinite(exact)
    cfg = noise.laser_config(dict(RANGE_ONLY, scan_bias_sigma=0.01, sigma_rel=0.0))
    rng = np.random.default_rng(4)
    offsets = []
    for _ in range(60):
        d = laser.scan(room, T, CFG, rng, cfg).astype(np.float64)[fin] - exact[fin]
        assert np.ptp(d) < 1e-5                          # one offset for the whole scan
        offsets.append(d.mean())
    assert np.std(offsets) == pytest.approx(0.01, rel=0.25)
    assert abs(np.mean(offsets)) < 0.005


def test_grazing_walls_read_long(room):
    T = st.pose(ORIGIN, YAW)
    exact = laser.scan(room, T, CFG).astype(np.float64)
    fin = np.isfinite(exact)
    cfg = noise.laser_config(dict(RANGE_ONLY, incidence_k=0.01, incidence_max=0.05, sigma_rel=0.0))
    got = laser.scan(room, T, CFG, np.random.default_rng(1), cfg).astype(np.float64)
    err = got - exact
    cos = expected_cos_incidence(ORIGIN, YAW, CFG)
    want = np.minimum(0.01 * (1.0 / cos - 1.0), 0.05)
    assert np.allclose(err[fin], want[fin], atol=2e-3)
    assert err[fin & (cos > 0.95)].max() < 0.001       # head on: nothing
    assert err[fin & (cos < 0.55)].min() > 0.008        # grazing: centimetres
    assert err[fin].max() <= 0.05 + 1e-5


def test_mixed_returns_at_edges():
    cfg = noise.laser_config({"mixed_prob": 1.0, "mixed_jump": 0.1})
    r = np.array([1.0, 1.0, 1.0, 2.5, 2.5, np.inf, 2.5, 1.02])
    out = noise.mix_edge_returns(r, np.random.default_rng(0), cfg)
    assert 1.0 <= out[3] <= 2.5 and out[3] != 2.5         # the beam beyond the edge is mixed
    assert np.array_equal(out[[0, 1, 2, 4]], r[[0, 1, 2, 4]])
    assert np.isinf(out[5]) and out[7] == r[7]             # no partner / small step: untouched
    assert 1.02 <= out[6] <= 2.5                           # the far side of the 2.5 -> 1.02 edge
    never = noise.mix_edge_returns(r, np.random.default_rng(0), noise.laser_config({"mixed_prob": 0.0}))
    assert np.array_equal(never, r)
    with pytest.raises(ValueError, match="mixed_prob"):
        noise.laser_config({"mixed_prob": 1.5})
    with pytest.raises(ValueError, match="incidence_k"):
        noise.laser_config({"incidence_k": -0.01})


def test_seeded_noise_is_reproducible(room):
    T = st.pose(ORIGIN, YAW)
    cfg = noise.laser_config({})
    a = laser.scan(room, T, CFG, np.random.default_rng(5), cfg)
    b = laser.scan(room, T, CFG, np.random.default_rng(5), cfg)
    c = laser.scan(room, T, CFG, np.random.default_rng(6), cfg)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
