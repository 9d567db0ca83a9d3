"""Depth camera: rendering, back-projection, range gating, colour, PointCloud2 packing (no master)."""
import io
import math

import numpy as np
import pytest

from lab_sim.sensors import camera, noise
from lab_sim.sensors import testing as st
from ros_helpers import clouds

PINK = (1.0, 0.2, 0.6, 1.0)          # h = 330 deg, s = 0.8
GREEN = (0.1, 0.8, 0.2, 1.0)         # h = 129 deg
CFG = camera.camera_config({"width": 640, "height": 480, "hfov_deg": 58.0,
                            "near": 0.8, "far": 3.5, "rate_hz": 5.0})
BOX_C = np.array([2.5, 2.0, 0.06])   # pink box centre, 0.2 x 0.2 x 0.12 m
BOX_H = np.array([0.1, 0.1, 0.06])
GREEN_C = np.array([3.2, 2.4, 0.05])
CLOSE_C = np.array([4.0, 1.0, 1.5])  # a green cube in the air, for the "nearer than near" case
CAM_OBLIQUE = st.look_at([2.5, 0.3, 2.2], [2.5, 2.0, 0.0])


@pytest.fixture(scope="module")
def scene():
    client, kind = st.connect(prefer_egl=True)
    bodies = st.build_room(client)
    bodies["pink"] = st.add_box(client, BOX_C, BOX_H, PINK)
    bodies["green"] = st.add_box(client, GREEN_C, [0.05, 0.05, 0.05], GREEN)
    # a box 0.5 m in front of the "near" camera below (closer than near = 0.8 m)
    bodies["close"] = st.add_box(client, CLOSE_C, [0.05, 0.05, 0.05], GREEN)
    yield client, kind, bodies
    st.disconnect(client)


@pytest.fixture(scope="module")
def oblique(scene):
    client = scene[0]
    return camera.render(client, CAM_OBLIQUE, CFG)


def to_map(T, xyz):
    pts = xyz.reshape(-1, 3).astype(np.float64)
    return (pts @ T[:3, :3].T + T[:3, 3]).reshape(xyz.shape)


def project(T, p_map, cfg=CFG):
    """Pixel (u, v) of a map point (inverse pinhole)."""
    Tinv = np.linalg.inv(T)
    q = Tinv[:3, :3] @ p_map + Tinv[:3, 3]
    return cfg["fx"] * q[0] / q[2] + cfg["cx"], cfg["fy"] * q[1] / q[2] + cfg["cy"]


def test_intrinsics_match_xtion():
    assert CFG["fx"] == pytest.approx(320.0 / math.tan(math.radians(29.0)))
    assert CFG["vfov_deg"] == pytest.approx(45.1, abs=0.1)
    assert (CFG["cx"], CFG["cy"]) == (319.5, 239.5)


def test_bad_config_is_a_clear_error():
    with pytest.raises(ValueError, match="near < far"):
        camera.camera_config({"near": 3.0, "far": 1.0})
    with pytest.raises(ValueError, match="hfov"):
        camera.camera_config({"hfov_deg": 0})
    with pytest.raises(ValueError, match="4x4"):
        camera.view_matrix(np.eye(3))


def test_projection_matches_pybullet_fov_helper():
    import pybullet as p
    ref = p.computeProjectionMatrixFOV(CFG["vfov_deg"], 640 / 480.0, CFG["near_clip"],
                                       CFG["far_clip"])
    assert np.allclose(camera.projection_matrix(CFG), ref, atol=1e-5)


def test_linearize_depth_inverts_opengl():
    n, f = 0.02, 4.0
    z = np.array([0.05, 0.8, 2.0, 3.99])
    d = (f + n) / (f - n) * 0.5 + 0.5 - f * n / ((f - n) * z)   # window depth of z
    assert np.allclose(camera.linearize_depth(d, n, f), z, rtol=1e-9)


def test_cloud_is_organized_640x480(oblique):
    xyz, rgb = oblique
    assert xyz.shape == (480, 640, 3) and xyz.dtype == np.float32
    assert rgb.shape == (480, 640, 3) and rgb.dtype == np.uint8
    valid = np.isfinite(xyz[..., 2])
    assert 0.5 < valid.mean() <= 1.0


def test_points_lie_on_the_floor_plane(scene, oblique):
    """Every floor point of an oblique view back-projects onto z = 0 (tests fx, fy, cx, cy, pose)."""
    xyz, _ = oblique
    err, n = floor_error(CAM_OBLIQUE, xyz)
    assert n > 100000
    assert err.max() <= 1e-3, "floor points off the plane by up to %.2f mm" % (1e3 * err.max())
    T_roll = st.look_at([2.5, 0.3, 2.2], [2.7, 2.0, 0.0], up=(0.6, 0.0, 1.0))
    err, n = floor_error(T_roll, camera.render(scene[0], T_roll, CFG)[0])
    assert n > 100000 and err.max() <= 1e-3


def test_box_top_at_its_height_and_colour(oblique):
    xyz, rgb = oblique
    u, v = project(CAM_OBLIQUE, BOX_C + [0, 0, BOX_H[2]])
    u, v = int(round(u)), int(round(v))
    patch = xyz[v - 3:v + 4, u - 3:u + 4]
    pm = to_map(CAM_OBLIQUE, patch)
    assert np.all(np.abs(pm[..., 2] - 2 * BOX_H[2]) <= 1e-3)
    hsv = st.rgb_to_hsv(rgb[v - 3:v + 4, u - 3:u + 4])
    assert np.all(np.abs(hsv[..., 0] - 330.0) < 6.0), hsv[..., 0]
    assert np.all(np.abs(hsv[..., 1] - 0.8) < 0.08), hsv[..., 1]


def test_pink_pixels_are_exactly_the_pink_box(oblique):
    """Colour and geometry agree: every pixel of pink hue belongs to the pink box's surface."""
    xyz, rgb = oblique
    hsv = st.rgb_to_hsv(rgb)
    pink = (np.abs(hsv[..., 0] - 330.0) < 10.0) & (hsv[..., 1] > 0.6)
    assert pink.sum() > 500
    pm = to_map(CAM_OBLIQUE, xyz)[pink]
    inside = np.all(np.abs(pm - BOX_C) <= BOX_H + 2e-3, axis=1)
    assert inside.mean() > 0.99
    green = (np.abs(hsv[..., 0] - 129.0) < 10.0) & (hsv[..., 1] > 0.6)
    pg = to_map(CAM_OBLIQUE, xyz)[green]
    inside_g = np.all(np.abs(pg - GREEN_C) <= 0.05 + 2e-3, axis=1)
    assert green.sum() > 100 and inside_g.mean() > 0.99


def test_nan_outside_near_far(scene):
    client = scene[0]
    # looking horizontally along +y from x = 1: the far wall at y = 4 is 3.9 m away (> far)
    T = st.look_at([1.0, 0.1, 1.5], [1.0, 4.0, 1.5])
    xyz, _ = camera.render(client, T, CFG)
    z = xyz[..., 2]
    assert np.isnan(z[240, 320]), "wall beyond far must be NaN"
    # the cube in the air: its face 0.45 m away, nearer than near (and it hides the wall behind)
    T2 = st.look_at([4.0, 0.5, 1.5], [4.0, 4.0, 1.5])
    xyz2, _ = camera.render(client, T2, CFG)
    assert np.isnan(xyz2[240, 320, 2]), "an object nearer than near is no return (not the wall behind)"
    valid = np.isfinite(xyz2[..., 2])
    assert np.all(xyz2[..., 2][valid] >= CFG["near"]) and np.all(xyz2[..., 2][valid] <= CFG["far"])
    # looking up into empty sky: no return at all
    T3 = st.look_at([2.5, 2.0, 1.5], [2.5, 2.0, 10.0], up=(0, 1, 0))
    xyz3, _ = camera.render(client, T3, CFG)
    assert np.isnan(xyz3[..., 2]).all()


def floor_error(T, xyz):
    pm = to_map(T, xyz)
    floor = np.isfinite(pm[..., 2]) & (pm[..., 0] > 0.2) & (pm[..., 0] < 4.8) \
        & (pm[..., 1] > 0.2) & (pm[..., 1] < 3.8)
    for c, h in ((BOX_C, BOX_H), (GREEN_C, [0.05, 0.05, 0.05])):
        floor &= ~((np.abs(pm[..., 0] - c[0]) < h[0] + 0.05) & (np.abs(pm[..., 1] - c[1]) < h[1] + 0.05))
    return np.abs(pm[..., 2][floor]), floor.sum()


def test_tiny_renderer_fallback_gives_the_same_geometry(oblique):
    client_t, kind = st.connect(prefer_egl=False)
    try:
        assert kind == camera.TINY
        st.build_room(client_t)
        st.add_box(client_t, BOX_C, BOX_H, PINK)
        st.add_box(client_t, GREEN_C, [0.05, 0.05, 0.05], GREEN)
        st.add_box(client_t, CLOSE_C, [0.05, 0.05, 0.05], GREEN)
        T_roll = st.look_at([2.5, 0.3, 2.2], [2.7, 2.0, 0.0], up=(0.6, 0.0, 1.0))
        results = [(T, camera.render(client_t, T, CFG)) for T in (CAM_OBLIQUE, T_roll)]
    finally:
        st.disconnect(client_t)
    for T, (xyz_t, rgb_t) in results:
        err, n = floor_error(T, xyz_t)
        assert n > 100000 and err.max() <= 1e-3, "TinyRenderer floor error %.2f mm" % (1e3 * err.max())
    xyz_t, rgb_t = results[0][1]
    xyz, _ = oblique
    # same coverage as EGL within a few silhouette pixels
    assert abs(np.isfinite(xyz_t[..., 2]).mean() - np.isfinite(xyz[..., 2]).mean()) < 0.01
    hsv = st.rgb_to_hsv(rgb_t)
    pink = (np.abs(hsv[..., 0] - 330.0) < 10.0) & (hsv[..., 1] > 0.6)
    inside = np.all(np.abs(to_map(CAM_OBLIQUE, xyz_t)[pink] - BOX_C) <= BOX_H + 2e-3, axis=1)
    assert pink.sum() > 500 and inside.mean() > 0.99


def test_exact_when_noise_is_off(oblique):
    xyz, _ = oblique
    off = noise.depth_config(False)
    assert noise.add_depth_noise(xyz, np.random.default_rng(1), off) is xyz


def test_depth_noise_statistics_match_the_model(scene):
    """Floor seen straight down from 1, 2 and 3 m: the depth error's std is the model's own
    (white sigma(z) = 1.2 mm + 1.9 mm (z - 0.4)^2, the correlated part, the disparity
    quantization) within 15 %, unbiased, and the floor keeps its pixels (no edges there)."""
    client = scene[0]
    cfg = noise.depth_config({})
    rng = np.random.default_rng(7)
    fx = CFG["fx"] if "fx" in CFG else camera.camera_config(CFG)["fx"]
    for h in (1.0, 2.0, 3.0):
        T = st.look_at([2.5, 2.0, h], [2.5, 2.0, 0.0], up=(0, 1, 0))
        xyz, _ = camera.render(client, T, CFG)
        z0 = xyz[..., 2]
        zn = noise.add_depth_noise(xyz, rng, cfg, fx)[..., 2]
        pm = to_map(T, xyz)
        flat = np.isfinite(z0) & (np.abs(pm[..., 2]) < 1e-3)
        assert flat.sum() > 50000
        assert np.isfinite(zn[flat]).mean() > 0.99
        ok = flat & np.isfinite(zn)
        dz = (zn - z0)[ok].astype(np.float64)
        want = noise.depth_error_std(z0[ok].astype(np.float64), cfg, fx)
        assert np.std(dz) == pytest.approx(np.mean(want), rel=0.15), (h, np.std(dz), np.mean(want))
        assert abs(dz.mean()) < 0.15 * np.mean(want), (h, dz.mean())


def test_cloud_msg_layout_and_round_trip(oblique):
    xyz, rgb = oblique
    import rospy
    msg = clouds.to_cloud_msg(xyz, rgb, "hawk_rgb_optical_frame", rospy.Time(12, 5))
    assert (msg.height, msg.width, msg.point_step, msg.row_step) == (480, 640, 32, 640 * 32)
    assert not msg.is_dense and not msg.is_bigendian
    assert [(f.name, f.offset, f.datatype, f.count) for f in msg.fields] == [
        ("x", 0, 7, 1), ("y", 4, 7, 1), ("z", 8, 7, 1), ("rgb", 16, 7, 1)]
    assert len(msg.data) == 480 * 640 * 32
    buf = io.BytesIO()
    msg.serialize(buf)                       # genpy accepts the bytes payload
    from sensor_msgs.msg import PointCloud2
    back = PointCloud2().deserialize(buf.getvalue())
    xyz2, rgb2 = clouds.from_cloud_msg(back)
    assert np.array_equal(np.isnan(xyz2), np.isnan(xyz))
    assert np.array_equal(xyz2[np.isfinite(xyz2)], xyz[np.isfinite(xyz)])
    assert np.array_equal(rgb2, rgb)
    # openni2 packing: uint32 0x00RRGGBB in the float32 at offset 16
    raw = np.frombuffer(back.data, dtype=np.uint8).reshape(480, 640, 32)
    packed = raw[100, 200, 16:20].view(np.uint32)[0]
    r, g, b = rgb[100, 200]
    assert packed == (int(r) << 16 | int(g) << 8 | int(b))


def test_pack_points_rejects_mismatched_shapes():
    with pytest.raises(ValueError, match="same shape"):
        clouds.pack_points(np.zeros((4, 4, 3), np.float32), np.zeros((4, 5, 3), np.uint8))
