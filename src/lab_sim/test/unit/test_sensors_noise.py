"""Noise models: config parsing, the depth sigma(z) model, the Hawk's deterministic bias field."""
import os

import numpy as np
import pytest
import yaml

from lab_sim.sensors import noise
from ros_helpers.transforms import rpy_to_matrix

LAB_YAML = os.path.join(os.path.dirname(__file__), "..", "..", "config", "lab.yaml")


def lab_noise():
    with open(LAB_YAML) as f:
        return yaml.safe_load(f)["noise"]


def test_depth_sigma_model():
    cfg = noise.depth_config({})
    assert noise.depth_sigma(0.4, cfg) == pytest.approx(0.0012)
    assert noise.depth_sigma(1.4, cfg) == pytest.approx(0.0012 + 0.0019)
    assert noise.depth_sigma(3.4, cfg) == pytest.approx(0.0012 + 0.0019 * 9)


def test_depth_noise_moves_points_along_their_rays():
    rng = np.random.default_rng(2)
    xyz = np.zeros((40, 50, 3), np.float32)
    xyz[..., 0], xyz[..., 1], xyz[..., 2] = 0.3, -0.2, 2.0
    xyz[0, 0] = np.nan
    cfg = noise.depth_config({})
    out = noise.add_depth_noise(xyz, rng, cfg)
    assert np.isnan(out[0, 0]).all()
    ok = np.isfinite(out[..., 2])
    ratio = out[ok] / xyz[ok]
    assert np.allclose(ratio[:, 0], ratio[:, 2], rtol=1e-5)
    assert np.allclose(ratio[:, 1], ratio[:, 2], rtol=1e-5)
    # a small patch: the correlated part is nearly one offset, the rest the white noise + steps
    assert np.std(out[ok][:, 2] - 2.0) < noise.depth_error_std(2.0, cfg) * 1.5


def test_disparity_quantization_steps():
    cfg = noise.depth_config({"sigma_a": 0.0, "sigma_b": 0.0, "corr_rel": 0.0})
    assert noise.depth_step(2.5, cfg) == pytest.approx(0.018, abs=0.001)   # ~1.7-1.8 cm at 2.5 m
    assert noise.depth_step(1.0, cfg) == pytest.approx(noise.depth_step(2.0, cfg) / 4)
    z = np.linspace(0.8, 3.5, 4000, dtype=np.float32).reshape(40, 100)
    planes = np.stack([0.1 * z, -0.1 * z, z])
    out = noise.add_depth_noise_planes(planes.copy(), np.random.default_rng(0), dict(cfg, edge_jump=0.0, shadow=False))
    zq = out[2].astype(np.float64)
    steps = noise.XTION_FX * cfg["baseline"] / cfg["disparity_step_px"] / zq
    assert np.allclose(steps, np.rint(steps), atol=1e-3)             # on the disparity grid
    assert np.all(np.abs(zq - z) <= 0.5 * noise.depth_step(z, cfg) * 1.05 + 1e-6)
    near = np.unique(np.round(zq[(z > 2.45) & (z < 2.55)], 4))
    assert np.diff(near).min() == pytest.approx(0.018, abs=0.001)
    off = noise.depth_config({"sigma_a": 0.0, "sigma_b": 0.0, "corr_rel": 0.0, "disparity_step_px": 0.0,
                              "edge_jump": 0.0, "shadow": False})
    same = noise.add_depth_noise_planes(planes.copy(), np.random.default_rng(0), off)
    assert np.allclose(same, planes)


def test_correlated_noise_is_smooth_over_cells():
    f = noise.correlated_field((480, 640), 16, np.random.default_rng(3))
    assert f.std() == pytest.approx(1.0, rel=0.1)

    def corr(shift):
        return np.corrcoef(f[:, :-shift].ravel(), f[:, shift:].ravel())[0, 1]
    assert corr(1) > 0.95 and corr(64) < 0.2


def test_missing_pixels_at_depth_edges():
    """A near block (1.0 m) in front of a far wall (2.0 m): the projector's shadow left of it,
    as wide as the disparity difference, and a pixel either side of every edge."""
    H, W = 60, 200
    z = np.full((H, W), 2.0, np.float32)
    z[20:40, 100:140] = 1.0
    cfg = noise.depth_config({"edge_px": 1, "edge_jump": 0.05, "shadow": True})
    m = noise.depth_edge_mask(z, cfg)
    width = int(np.rint(noise.XTION_FX * cfg["baseline"] * (1 / 1.0 - 1 / 2.0)))   # 22 px
    row = m[30]
    assert row[100 - width:100].all() and not row[100 - width - 2]          # the shadow, left
    assert row[139] and row[140] and not row[142]                           # edge band, right
    assert not m[5].any() and not m[30, 105:135].any()                      # away from edges
    assert m[19, 110] and m[20, 110] and m[40, 110]                         # top and bottom
    planes = np.stack([0 * z, 0 * z, z])
    out = noise.add_depth_noise_planes(planes, np.random.default_rng(1), cfg)
    assert np.array_equal(np.isnan(out[2]), m)


def test_switches():
    assert noise.noise_configs(None)[0]["enabled"] is False
    assert all(not c["enabled"] for c in noise.noise_configs({"enabled": False}))
    d, l, b = noise.noise_configs({"depth": {"enabled": False}, "laser": {}, "hawk_bias": {}})
    assert (d["enabled"], l["enabled"], b["enabled"]) == (False, True, True)
    with pytest.raises(ValueError, match="unknown keys"):
        noise.depth_config({"sigma": 0.1})
    with pytest.raises(ValueError, match="origin"):
        noise.hawk_bias_config({"origin": [1.0]})


def test_lab_yaml_noise_blocks_parse():
    d, l, b = noise.noise_configs(lab_noise())
    assert d["sigma_a"] == pytest.approx(0.0012) and d["sigma_b"] == pytest.approx(0.0019)
    assert l["sigma_rel"] == pytest.approx(0.01) and l["clip_rel"] == pytest.approx(0.03)
    assert l["bias"] == 0.0
    assert b["enabled"]


WALL_T = np.eye(4)
WALL_T[:3, :3] = rpy_to_matrix([-np.radians(90 + 62), 0.0, 0.0])   # the wall camera
WALL_T[:3, 3] = [2.0, 0.1, 2.2]


def floor_grid():
    """The wall camera's floor footprint, roughly: x 0.3..3.7, y 0.3..2.8."""
    x, y = np.meshgrid(np.linspace(0.3, 3.7, 35), np.linspace(0.3, 2.8, 26))
    return np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)


def in_view(pts_map, T=WALL_T, half_fov=(np.tan(np.radians(29.0)), 0.75 * np.tan(np.radians(29.0)))):
    opt = (pts_map - T[:3, 3]) @ T[:3, :3]
    return (np.abs(opt[:, 0] / opt[:, 2]) < half_fov[0]) & (np.abs(opt[:, 1] / opt[:, 2]) < half_fov[1])


def test_hawk_bias_is_a_few_cm_smooth_and_on_the_floor():
    cfg = noise.hawk_bias_config(lab_noise()["hawk_bias"])
    assert cfg["model"] == "lens"
    pts = floor_grid()
    off = noise.hawk_bias_offset(pts, cfg, WALL_T)
    mag = np.linalg.norm(off, axis=1)[in_view(pts)]
    assert 0.02 < np.median(mag) < 0.08 and mag.max() < 0.2, (np.median(mag), mag.max())
    assert np.abs(off[:, 2]).max() < 1e-9          # parallel to the floor: the floor stays planar
    # position dependent: it varies over the floor by several centimetres
    assert np.ptp(off[in_view(pts), 0]) > 0.03 and np.ptp(off[in_view(pts), 1]) > 0.03
    # smooth: neighbours 10 cm apart in view differ by less than 1.5 cm
    grid, seen = off.reshape(26, 35, 3), in_view(pts).reshape(26, 35)
    assert np.abs(np.diff(grid, axis=1)[seen[:, 1:] & seen[:, :-1]]).max() < 0.015
    assert np.abs(np.diff(grid, axis=0)[seen[1:] & seen[:-1]]).max() < 0.015
    # not separable: the x offset's change along x depends on y (and vice versa)
    gx = np.diff(grid[..., 0], axis=1)
    assert np.ptp(gx[[5, 20], 10:25].mean(axis=1)) > 1e-3
    with pytest.raises(ValueError, match="camera pose"):
        noise.hawk_bias_offset(pts, cfg)
    with pytest.raises(ValueError, match="model"):
        noise.hawk_bias_config({"model": "spline"})
    with pytest.raises(ValueError, match="shift"):
        noise.hawk_bias_config({"shift": [0.1]})


def test_lens_bias_moves_the_published_points_as_documented():
    cfg = noise.hawk_bias_config(lab_noise()["hawk_bias"])
    pts_map = floor_grid()
    xyz = ((pts_map - WALL_T[:3, 3]) @ WALL_T[:3, :3]).reshape(26, 35, 3).astype(np.float32)
    out = noise.apply_hawk_bias(xyz, WALL_T, cfg)
    meas = out.reshape(-1, 3).astype(np.float64) @ WALL_T[:3, :3].T + WALL_T[:3, 3]
    assert np.allclose(meas - pts_map, noise.hawk_bias_offset(pts_map, cfg, WALL_T), atol=2e-5)
    # sideways by Z * delta in the optical frame, before the floor-normal part is removed
    opt = xyz.reshape(-1, 3).astype(np.float64)
    dx, dy = noise.lens_delta(opt[:, 0] / opt[:, 2], opt[:, 1] / opt[:, 2], cfg)
    o = np.stack([dx, dy, 0 * dx], 1) * opt[:, 2:3]
    o_map = o @ WALL_T[:3, :3].T
    assert np.allclose((meas - pts_map)[:, :2], o_map[:, :2], atol=2e-5)


def test_hawk_bias_is_deterministic_and_learnable():
    """Same field whatever the seed (it comes from the lab file); a quadratic fit recovers the
    polynomial model."""
    cfg = noise.hawk_bias_config({"origin": [2.0, 1.5], "dx": [0.015, 0.010, -0.008], "dy": [-0.020, 0.006, 0.012]})
    assert cfg["model"] == "polynomial"
    T = WALL_T
    pts_map = floor_grid()
    pts_opt = (pts_map - T[:3, 3]) @ T[:3, :3]
    xyz = pts_opt.reshape(26, 35, 3).astype(np.float32)
    outs = []
    for seed in (1, 2, 3):
        np.random.seed(seed)                              # nothing random is involved
        outs.append(noise.apply_hawk_bias(xyz, T, cfg))
    assert np.array_equal(outs[0], outs[1]) and np.array_equal(outs[1], outs[2])
    meas_map = outs[0].reshape(-1, 3).astype(np.float64) @ T[:3, :3].T + T[:3, 3]
    err = meas_map - pts_map
    assert np.allclose(err, noise.hawk_bias_offset(pts_map, cfg), atol=2e-5)
    u, v = pts_map[:, 0] - cfg["origin"][0], pts_map[:, 1] - cfg["origin"][1]
    A = np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], axis=1)
    coef, *_ = np.linalg.lstsq(A, err[:, :2], rcond=None)
    assert np.allclose(coef[:, 0], cfg["dx"], atol=1e-4)
    assert np.allclose(coef[:, 1], cfg["dy"], atol=1e-4)
    off = noise.hawk_bias_config(False)
    assert noise.apply_hawk_bias(xyz, T, off) is xyz


def test_hawk_drift_is_seeded_about_drift_sigma_at_the_centre_and_off_by_default():
    """The field of the day (noise.hawk_bias_drifted): the same seed the same drift, other seeds
    other drifts; at the image centre the floor moves by ~drift_sigma per map axis; no drift with
    drift_sigma 0 (the default), a disabled field or no seed."""
    cfg = noise.hawk_bias_config(lab_noise()["hawk_bias"])
    sigma = cfg["drift_sigma"]
    assert 0.005 <= sigma <= 0.01                                 # lab.yaml: ~1 cm calibration -> run
    assert noise.hawk_bias_drifted(cfg, 4, WALL_T) == noise.hawk_bias_drifted(cfg, 4, WALL_T)
    o = WALL_T[:3, 3]
    d = WALL_T[:3, 2]
    centre = (o + d * (-o[2] / d[2]))[None, :]
    base = noise.hawk_bias_offset(centre, cfg, WALL_T)[0]
    moves = np.array([noise.hawk_bias_offset(centre, noise.hawk_bias_drifted(cfg, s, WALL_T), WALL_T)[0] - base
                      for s in range(200)])
    assert np.abs(moves[:, 2]).max() < 1e-9                       # still parallel to the floor
    assert np.std(moves[:, 0]) == pytest.approx(sigma, rel=0.2)
    assert np.std(moves[:, 1]) == pytest.approx(sigma, rel=0.2)
    assert noise.hawk_bias_drifted(dict(cfg, drift_sigma=0.0), 4, WALL_T) == dict(cfg, drift_sigma=0.0)
    assert noise.hawk_bias_drifted(cfg, None, WALL_T) is cfg
    assert noise.hawk_bias_config({})["drift_sigma"] == 0.0
    poly = noise.hawk_bias_config({"dx": [0.01], "dy": [0.0], "drift_sigma": 0.02})
    moved = noise.hawk_bias_drifted(poly, 3, WALL_T)
    assert moved["dx"][0] != poly["dx"][0] and moved["dx"][1:] == poly["dx"][1:]
    with pytest.raises(ValueError, match="drift_sigma"):
        noise.hawk_bias_config({"drift_sigma": -0.01})
