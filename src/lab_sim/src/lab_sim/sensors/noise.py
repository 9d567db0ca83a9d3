"""Sensor noise models (ROS-free, numpy only).

Every random function takes a ``numpy.random.Generator`` so that the bridge's seed decides the
noise; the Hawk bias is deterministic (a smooth field whose coefficients live in lab.yaml) so
that a calibration can learn it.

Config blocks (lab.yaml ``noise:``; every key optional, defaults below):

``depth`` (a structured-light camera like the XTion / Kinect, applied along each pixel's ray)::

    enabled: true
    sigma_a: 0.0012    # m, sigma at z = z0
    sigma_b: 0.0019    # m, quadratic coefficient: sigma(z) = sigma_a + sigma_b * (z/m - z0)^2
    z0: 0.4            # m
    corr_rel: 0.5      # spatially correlated part: corr_rel * sigma(z), smooth over ...
    corr_px: 16        # ... cells of this many pixels (bilinear between cell centres)
    baseline: 0.075    # m, IR projector to IR camera (along the optical x axis)
    disparity_step_px: 0.125   # disparity quantization (1/8 px): depth steps z^2 * step / (f b)
                               # = 1.8 cm at 2.5 m with f = 577 px (0 = no quantization)
    edge_jump: 0.05    # m, pixels within edge_px of a depth jump larger than this are missing
    edge_px: 1
    shadow: true       # the projector's shadow: background pixels left of a nearer surface
                       # (disparity difference wide, in pixels) are missing

Order: missing pixels from the true depth (shadow and edges), then white + correlated noise in
z, then the disparity quantization; each point moves along its own ray.

``laser`` (Hokuyo URG-04LX; the thesis: wall positions still off by several cm)::

    enabled: true
    sigma_rel: 0.01         # sigma = 1 % of the range
    clip_rel: 0.03          # the error is clipped at 3 % of the range
    bias: 0.0               # m, constant range bias (none unless configured)
    scan_bias_sigma: 0.02   # m, a range bias drawn per scan, N(0, sigma)
    incidence_k: 0.01       # m, grazing walls read long: k * (1 / cos(incidence) - 1) ...
    incidence_max: 0.05     # m, ... at most this
    mixed_jump: 0.1         # m, neighbouring beams differing by more hit an edge ...
    mixed_prob: 0.5         # ... and with this probability the edge beam returns a mixed
                            # range, uniform between the near and the far surface

``hawk_bias`` (wall camera, position dependent): a field fixed by the lab file (not the seed),
plus a seeded per-run drift of ``drift_sigma`` (:func:`hawk_bias_drifted`: the field of the day
drifts between the calibration and the runs). Two models of the fixed field:

``model: lens`` (the default) — what the thesis suspected (6.2: "a distortion of the camera
lens or a wrong parameter when registering the RGB image onto the IR image"): the driver
reprojects every pixel with a pinhole model, but the camera's rays are bent by an uncorrected
lens distortion (OpenCV's radial k1, k2 and tangential p1, p2 in normalized image coordinates)
and shifted by an RGB/IR registration error (``shift``, normalized units = rad; 1 px of the
640 x 480 XTion = 1/577 = 0.0017). A point at normalized image position (x, y) and optical
depth Z moves sideways by Z * delta(x, y)::

    r2 = x^2 + y^2,  rad = k1 r2 + k2 r2^2
    delta_x = x rad + 2 p1 x y + p2 (r2 + 2 x^2) + shift[0]
    delta_y = y rad + p1 (r2 + 2 y^2) + 2 p2 x y + shift[1]

The displacement is kept parallel to the floor (its component along map z is removed), so the
floor stays planar, as the thesis' 5 mm floor RANSAC found it: a warped floor would hide the
12 mm eraser. On the floor the field is smooth and not separable in x and y, a few cm (more
towards the image corners), so per-direction linear factors (the thesis' correction) leave
centimetres and a denser calibration with interpolation is needed::

    enabled: true
    model: lens
    k1: -0.10
    k2: 0.0
    p1: 0.014
    p2: -0.012
    shift: [0.022, 0.014]

``model: polynomial`` — an offset in map evaluated at each point's true (x, y) (the old field;
tests use it for exact checks)::

    origin: [2.0, 1.5]       # m, (x0, y0) in map; u = x - x0, v = y - y0
    # offset in map (m) per axis: coefficients of [1, u, v, u^2, u*v, v^2] (shorter lists are
    # padded with zeros; an axis left out has no bias)
    dx: [0.015, 0.010, -0.008]
    dy: [-0.020, 0.006, 0.012]
    dz: [0.0]

A block that gives dx/dy/dz without ``model`` is a polynomial one. Either way the published
point is T_optical_map * (p + b(p)) with b(p) in map.
"""
import numpy as np

DEPTH_DEFAULTS = {"enabled": True, "sigma_a": 0.0012, "sigma_b": 0.0019, "z0": 0.4,
                  "corr_rel": 0.5, "corr_px": 16, "baseline": 0.075, "disparity_step_px": 0.125,
                  "edge_jump": 0.05, "edge_px": 1, "shadow": True}
XTION_FX = 320.0 / 0.5543090514527703   # px, 640 wide at 58 deg (tan 29 deg): the default focal
LASER_DEFAULTS = {"enabled": True, "sigma_rel": 0.01, "clip_rel": 0.03, "bias": 0.0,
                  "scan_bias_sigma": 0.02, "incidence_k": 0.01, "incidence_max": 0.05,
                  "mixed_jump": 0.1, "mixed_prob": 0.5}
HAWK_BIAS_DEFAULTS = {
    "enabled": True,
    "model": "lens",
    # lens: distortion and registration shift in normalized image coordinates
    "k1": -0.10, "k2": 0.0, "p1": 0.014, "p2": -0.012, "shift": [0.022, 0.014],
    # polynomial: offset in map (m)
    "origin": [2.0, 1.5],
    "dx": [0.015, 0.010, -0.008],
    "dy": [-0.020, 0.006, 0.012],
    "dz": [0.0],
    # the seeded per-run drift on top of the fixed field (m, 1 sigma per map axis of the floor
    # offset at the image centre; 0 = the fixed field only): see hawk_bias_drifted
    "drift_sigma": 0.0,
}
# the random stream of the Hawk's drift: numpy.random.default_rng([lab seed, HAWK_DRIFT_STREAM])
HAWK_DRIFT_STREAM = 0x4A57
HAWK_BIAS_MODELS = ("lens", "polynomial")
LENS_KEYS = ("k1", "k2", "p1", "p2")
BIAS_AXES = ("dx", "dy", "dz")
N_BIAS_TERMS = 6


def _block(cfg, defaults, name):
    """Merge one noise block with its defaults; None/False -> disabled, True -> defaults."""
    out = dict(defaults)
    if cfg is None or cfg is False:
        out["enabled"] = False
        return out
    if cfg is True:
        return out
    if not isinstance(cfg, dict):
        raise ValueError("noise.%s must be a mapping, true/false or empty, got %r" % (name, cfg))
    unknown = set(cfg) - set(defaults)
    if unknown:
        raise ValueError("noise.%s: unknown keys %s (known: %s)"
                         % (name, sorted(unknown), sorted(defaults)))
    out.update(cfg)
    out["enabled"] = bool(out["enabled"])
    return out


def depth_config(cfg):
    out = _block(cfg, DEPTH_DEFAULTS, "depth")
    for key in ("sigma_a", "sigma_b", "z0", "corr_rel", "baseline", "disparity_step_px", "edge_jump"):
        out[key] = float(out[key])
        if key != "z0" and out[key] < 0:
            raise ValueError("noise.depth.%s must be >= 0, got %r" % (key, out[key]))
    for key in ("corr_px", "edge_px"):
        out[key] = int(out[key])
        if out[key] < (1 if key == "corr_px" else 0):
            raise ValueError("noise.depth.%s must be >= %d, got %r" % (key, 1 if key == "corr_px" else 0, out[key]))
    if out["disparity_step_px"] > 0 and out["baseline"] <= 0:
        raise ValueError("noise.depth.baseline must be > 0 with a disparity quantization")
    out["shadow"] = bool(out["shadow"])
    return out


def laser_config(cfg):
    out = _block(cfg, LASER_DEFAULTS, "laser")
    for key in LASER_DEFAULTS:
        if key != "enabled":
            out[key] = float(out[key])
    negative = [k for k in LASER_DEFAULTS if k not in ("enabled", "bias") and out[k] < 0]
    if negative:
        raise ValueError("noise.laser: %s must be >= 0" % ", ".join(sorted(negative)))
    if out["mixed_prob"] > 1.0:
        raise ValueError("noise.laser.mixed_prob must be in [0, 1], got %r" % out["mixed_prob"])
    return out


def hawk_bias_config(cfg):
    out = _block(cfg, HAWK_BIAS_DEFAULTS, "hawk_bias")
    if cfg and any(a in cfg for a in BIAS_AXES):
        out["model"] = cfg.get("model", "polynomial")   # the old form: a map polynomial
        for axis in BIAS_AXES:          # a configured field: axes left out have no bias
            out[axis] = cfg.get(axis, [0.0])
    if out["model"] not in HAWK_BIAS_MODELS:
        raise ValueError("noise.hawk_bias.model must be one of %s, got %r" % (HAWK_BIAS_MODELS, out["model"]))
    try:
        for key in LENS_KEYS:
            out[key] = float(out[key])
        shift = [float(c) for c in out["shift"]]
    except (TypeError, ValueError):
        raise ValueError("noise.hawk_bias: %s must be numbers and shift [sx, sy], got %r"
                         % (", ".join(LENS_KEYS), {k: out[k] for k in LENS_KEYS + ("shift",)}))
    if len(shift) != 2:
        raise ValueError("noise.hawk_bias.shift must be [sx, sy], got %r" % (out["shift"],))
    out["shift"] = shift
    origin = [float(c) for c in out["origin"]]
    if len(origin) != 2:
        raise ValueError("noise.hawk_bias.origin must be [x0, y0], got %r" % (out["origin"],))
    out["origin"] = origin
    out["drift_sigma"] = float(out["drift_sigma"])
    if out["drift_sigma"] < 0:
        raise ValueError("noise.hawk_bias.drift_sigma must be >= 0, got %r" % out["drift_sigma"])
    for axis in BIAS_AXES:
        coeffs = [float(c) for c in (out[axis] or [])]
        if len(coeffs) > N_BIAS_TERMS:
            raise ValueError("noise.hawk_bias.%s: at most %d coefficients [1, u, v, u^2, u*v, v^2]"
                             % (axis, N_BIAS_TERMS))
        out[axis] = coeffs + [0.0] * (N_BIAS_TERMS - len(coeffs))
    return out


def hawk_bias_drifted(cfg, seed, T_map_optical):
    """The bias config of the lab on the day of ``seed``: the fixed field plus a seeded drift
    (SPEC §9: "a seeded drift between the calibration and the runs"; the thesis calibrated once
    and tested later). The same seed gives the same drift (stream [seed, HAWK_DRIFT_STREAM]), so
    a calibration made at one seed and runs at others see different fields.

    The drift is a common shift of drift_sigma (m, 1 sigma per map axis) of the floor points at the
    image centre. ``lens``: the RGB/IR registration shift moves by drift_sigma / Z_c (Z_c = the
    optical depth of the floor at the image centre; further points move proportionally more, as a
    registration drift does); ``polynomial``: the constant terms of dx and dy move by drift_sigma.
    drift_sigma 0, a disabled field or seed None: ``cfg`` unchanged."""
    if seed is None or not cfg["enabled"] or cfg["drift_sigma"] <= 0.0:
        return cfg
    d = np.random.default_rng([int(seed), HAWK_DRIFT_STREAM]).standard_normal(2) * cfg["drift_sigma"]
    out = dict(cfg)
    if cfg["model"] == "lens":
        T = np.asarray(T_map_optical, dtype=np.float64)
        z_c = abs(T[2, 3] / T[2, 2]) if abs(T[2, 2]) > 1e-6 else 1.0   # centre ray to the floor
        # the optical x axis' floor part runs along map x (R[0, 0]), the optical y axis' along
        # map y (R[1, 1]; the camera looks along +y); a camera turned away from that stays unshifted
        gx, gy = (T[0, 0] * z_c, T[1, 1] * z_c)
        out["shift"] = [cfg["shift"][0] + (d[0] / gx if abs(gx) > 1e-3 else 0.0),
                        cfg["shift"][1] + (d[1] / gy if abs(gy) > 1e-3 else 0.0)]
    else:
        out["dx"] = [cfg["dx"][0] + d[0]] + list(cfg["dx"][1:])
        out["dy"] = [cfg["dy"][0] + d[1]] + list(cfg["dy"][1:])
    return out


def noise_configs(noise_cfg):
    """Split the lab.yaml ``noise`` block into (depth, laser, hawk_bias) configs.

    ``noise_cfg`` None/False, or a mapping with ``enabled: false``, switches everything off.
    Keys that are not sensor blocks (e.g. the base's odometry noise) are ignored here.
    """
    if noise_cfg is None or noise_cfg is False:
        return depth_config(None), laser_config(None), hawk_bias_config(None)
    if noise_cfg is True:
        noise_cfg = {}
    if not isinstance(noise_cfg, dict):
        raise ValueError("noise config must be a mapping or true/false, got %r" % (noise_cfg,))
    if not noise_cfg.get("enabled", True):
        return depth_config(None), laser_config(None), hawk_bias_config(None)
    return (depth_config(noise_cfg.get("depth", {})),
            laser_config(noise_cfg.get("laser", {})),
            hawk_bias_config(noise_cfg.get("hawk_bias", {})))


# --- depth -------------------------------------------------------------------------------------

def depth_sigma(z, cfg):
    """sigma(z) in m of the white axial depth noise for depth z (m), array or scalar."""
    z = np.asarray(z, dtype=np.float64)
    return cfg["sigma_a"] + cfg["sigma_b"] * (z - cfg["z0"]) ** 2


def depth_step(z, cfg, fx=XTION_FX):
    """Depth quantization step (m) at depth z: z^2 * disparity_step / (fx * baseline)."""
    if cfg["disparity_step_px"] <= 0:
        return np.zeros_like(np.asarray(z, dtype=np.float64))
    return np.asarray(z, dtype=np.float64) ** 2 * cfg["disparity_step_px"] / (fx * cfg["baseline"])


def depth_error_std(z, cfg, fx=XTION_FX):
    """The model's total std (m) of the depth error at z: white and correlated noise and the
    quantization (uniform, step^2 / 12)."""
    sig = depth_sigma(z, cfg)
    return np.sqrt(sig ** 2 * (1.0 + cfg["corr_rel"] ** 2) + depth_step(z, cfg, fx) ** 2 / 12.0)


_interp_cache = {}


def _linear_weights(n_out, cell):
    """(k, w0, w1, n_cells): output sample i = w0[i] * cell value k[i] + w1[i] * value k[i] + 1,
    linear between cell centres, scaled so unit-variance cell values give unit variance (cached)."""
    key = (n_out, cell)
    got = _interp_cache.get(key)
    if got is None:
        pos = (np.arange(n_out) + 0.5) / cell + 0.5       # in cell units, centres at k
        k = np.floor(pos).astype(np.intp)
        n_cells = int(k[-1]) + 2
        f = pos - k
        norm = np.sqrt((1.0 - f) ** 2 + f ** 2)
        got = (k, ((1.0 - f) / norm).astype(np.float32), (f / norm).astype(np.float32), n_cells)
        _interp_cache[key] = got
    return got


def correlated_field(shape, cell, rng):
    """(H, W) float32 Gaussian field, unit std per pixel, smooth over ``cell`` pixels (cell-centre
    values, bilinear in between: two gathers per axis, no dense interpolation matrix)."""
    H, W = shape
    kr, r0, r1, nr = _linear_weights(H, cell)
    kc, c0, c1, nc = _linear_weights(W, cell)
    g = rng.standard_normal((nr, nc), dtype=np.float32)
    rows = g[kr] * r0[:, None] + g[kr + 1] * r1[:, None]          # (H, nc)
    out = rows[:, kc] * c0
    out += rows[:, kc + 1] * c1
    return out


def depth_edge_mask(z, cfg, fx=XTION_FX):
    """(H, W) bool: pixels a structured-light camera leaves empty at depth edges, from the true
    depth z (NaN = no return): within ``edge_px`` of a jump > ``edge_jump`` (either axis), and
    with ``shadow`` the projector's shadow left of every nearer surface (baseline along +x:
    ``round(fx * baseline * (1/z_near - 1/z_far))`` background pixels)."""
    H, W = z.shape
    mask = np.zeros((H, W), dtype=bool)
    with np.errstate(invalid="ignore"):
        if cfg["edge_px"] > 0 and cfg["edge_jump"] > 0:
            jx = np.abs(z[:, 1:] - z[:, :-1]) > cfg["edge_jump"]
            jy = np.abs(z[1:, :] - z[:-1, :]) > cfg["edge_jump"]
            for k in range(cfg["edge_px"]):
                mask[:, k + 1:] |= jx[:, :W - 1 - k]
                mask[:, :W - 1 - k] |= jx[:, k:]
                mask[k + 1:, :] |= jy[:H - 1 - k, :]
                mask[:H - 1 - k, :] |= jy[k:, :]
        if cfg["shadow"] and cfg["baseline"] > 0:
            # pair (u-1 far, u near): the shadow covers u-1 .. u-w
            inv = np.float32(fx * cfg["baseline"]) / z        # disparity (px)
            w = inv[:, 1:] - inv[:, :-1]                     # > 0 where u is nearer than u-1
            edge = w >= 0.5                                  # NaN compares False
            rows = np.nonzero(edge.any(axis=1))[0]           # only rows with a shadow
            if rows.size:
                w = np.rint(w[rows])
                # pair j (pixels j, j + 1) shadows [j + 1 - w, j]: pixel m is in a shadow iff
                # some j >= m starts its shadow at or before m (a reversed running minimum)
                cols = np.arange(W - 1, dtype=np.float32)
                start = np.where(edge[rows], cols + 1.0 - w, np.float32(np.inf))
                reach = np.minimum.accumulate(start[:, ::-1], axis=1)[:, ::-1]
                mask[rows, :W - 1] |= reach <= cols
    return mask


def add_depth_noise_planes(planes, rng, cfg, fx=XTION_FX):
    """In place on xyz planes (3, H, W) in the optical frame: missing pixels at depth edges,
    white + correlated axial noise, disparity quantization; each point moved along its ray."""
    if not cfg["enabled"] or rng is None:
        return planes
    z = planes[2]
    missing = depth_edge_mask(z, cfg, fx)
    t = z - np.float32(cfg["z0"])
    t *= t
    t *= np.float32(cfg["sigma_b"])
    t += np.float32(cfg["sigma_a"])                      # sigma(z)
    n = rng.standard_normal(z.shape, dtype=np.float32)
    if cfg["corr_rel"] > 0:
        n += np.float32(cfg["corr_rel"]) * correlated_field(z.shape, cfg["corr_px"], rng)
    t *= n                                               # dz
    t += z                                               # z + dz
    if cfg["disparity_step_px"] > 0:
        fb_step = np.float32(fx * cfg["baseline"] / cfg["disparity_step_px"])   # z * d / step
        with np.errstate(invalid="ignore", divide="ignore"):
            np.divide(fb_step, t, out=t)                 # disparity in steps
            np.rint(t, out=t)
            np.divide(fb_step, t, out=t)                 # quantized depth
    with np.errstate(invalid="ignore", divide="ignore"):
        t /= z                                           # (z + dz) / z
    t[missing] = np.nan
    planes *= t[None]
    return planes


def add_depth_noise(xyz, rng, cfg, fx=XTION_FX):
    """Return a copy of the organized cloud ``xyz`` (H, W, 3, optical frame) with the depth
    model (``add_depth_noise_planes``; ``fx`` = the camera's focal length in pixels).

    Each point moves along its own ray (x, y, z scale together), so the pixel it belongs to
    stays the same, as in a structured-light camera. NaN points stay NaN.
    """
    if not cfg["enabled"] or rng is None:
        return xyz
    planes = np.ascontiguousarray(np.moveaxis(np.asarray(xyz, dtype=np.float32), -1, 0))
    add_depth_noise_planes(planes, rng, cfg, fx)
    return np.ascontiguousarray(np.moveaxis(planes, 0, -1))


# --- laser -------------------------------------------------------------------------------------

def mix_edge_returns(ranges, rng, cfg):
    """Mixed pixels: where two neighbouring finite returns differ by more than ``mixed_jump``,
    the beam on the far side of the edge returns, with probability ``mixed_prob``, a range drawn
    uniformly between the two surfaces (its footprint straddles the edge). Returns a copy."""
    out = np.array(ranges, dtype=np.float64)
    if out.size < 2 or cfg["mixed_prob"] <= 0.0:
        return out
    a, b = out[:-1], out[1:]
    with np.errstate(invalid="ignore"):
        edge = np.isfinite(a) & np.isfinite(b) & (np.abs(b - a) > cfg["mixed_jump"])
    idx = np.nonzero(edge)[0]
    if idx.size == 0:
        return out
    far = np.where(out[idx + 1] > out[idx], idx + 1, idx)        # the beam beyond the edge
    near_r = np.minimum(out[idx], out[idx + 1])
    far_r = np.maximum(out[idx], out[idx + 1])
    hit = rng.random(idx.size) < cfg["mixed_prob"]
    u = rng.random(idx.size)
    out[far[hit]] = near_r[hit] + u[hit] * (far_r[hit] - near_r[hit])
    return out


def incidence_error(cos_incidence, cfg):
    """Range error (m, >= 0) of a return hitting its surface at an angle whose cosine is given
    (1 = head on): k * (1 / cos - 1), at most ``incidence_max`` (grazing walls read long)."""
    c = np.clip(np.abs(np.asarray(cos_incidence, dtype=np.float64)), 1e-3, 1.0)
    return np.minimum(cfg["incidence_k"] * (1.0 / c - 1.0), cfg["incidence_max"])


def add_laser_noise(ranges, rng, cfg, valid=None, cos_incidence=None):
    """Range noise of one scan: mixed returns at edges (``mix_edge_returns``), the incidence
    error where ``cos_incidence`` (per beam) is given, N(0, (sigma_rel*r)^2) clipped at
    +-clip_rel*r, then a per-scan bias N(0, scan_bias_sigma) plus the constant ``bias``.

    ``valid`` (bool array) selects the returns to perturb; by default every finite range.
    """
    ranges = np.asarray(ranges, dtype=np.float64)
    if not cfg["enabled"] or rng is None:
        return ranges
    if valid is None:
        valid = np.isfinite(ranges)
    out = ranges.copy()
    out[~valid] = np.inf                    # not perturbed, and no edge partner for mixing
    out = mix_edge_returns(out, rng, cfg)
    if cos_incidence is not None:
        out[valid] += incidence_error(np.asarray(cos_incidence)[valid], cfg)
    r = out[valid]
    err = rng.standard_normal(r.shape) * cfg["sigma_rel"] * r
    lim = cfg["clip_rel"] * r
    scan_bias = rng.standard_normal() * cfg["scan_bias_sigma"]
    out[valid] = r + np.clip(err, -lim, lim) + scan_bias + cfg["bias"]
    out[~valid] = ranges[~valid]
    return out


# --- hawk bias ---------------------------------------------------------------------------------

def _poly(u, v, c, dtype):
    """c0 + c1 u + c2 v + c3 u^2 + c4 u v + c5 v^2, skipping zero terms."""
    out = np.full(u.shape, c[0], dtype=dtype)
    for coef, term in ((c[1], lambda: u), (c[2], lambda: v), (c[3], lambda: u * u),
                       (c[4], lambda: u * v), (c[5], lambda: v * v)):
        if coef != 0.0:
            out += dtype(coef) * term()
    return out


def lens_delta(x, y, cfg):
    """Sideways ray error (delta_x, delta_y) per unit optical depth at normalized image
    coordinates (x, y) (arrays of one dtype): the ``lens`` model's distortion + shift."""
    dt = x.dtype.type
    r2 = x * x + y * y
    rad = dt(cfg["k1"]) * r2 + dt(cfg["k2"]) * r2 * r2
    p1, p2 = dt(cfg["p1"]), dt(cfg["p2"])
    dx = x * rad + dt(2) * p1 * x * y + p2 * (r2 + dt(2) * x * x) + dt(cfg["shift"][0])
    dy = y * rad + p1 * (r2 + dt(2) * y * y) + dt(2) * p2 * x * y + dt(cfg["shift"][1])
    return dx, dy


def hawk_bias_offset(points_map, cfg, T_map_optical=None):
    """Bias offset (N, 3) in map (m) for true points (N, 3) in map. The ``lens`` model needs the
    camera pose ``T_map_optical`` (4x4); the ``polynomial`` one is a field over map (x, y)."""
    pts = np.asarray(points_map).reshape(-1, 3)
    dtype = np.float32 if pts.dtype == np.float32 else np.float64
    pts = pts.astype(dtype, copy=False)
    if not cfg["enabled"]:
        return np.zeros_like(pts)
    if cfg["model"] == "lens":
        if T_map_optical is None:
            raise ValueError("the lens hawk_bias model needs the camera pose T_map_optical")
        T = np.asarray(T_map_optical, dtype=np.float64)
        opt = ((pts - T[:3, 3]) @ T[:3, :3]).T.astype(dtype)
        planes = opt.copy()
        _apply_lens_planes(planes, T, cfg)
        return ((planes - opt).T @ T[:3, :3].T).astype(dtype)
    u = pts[:, 0] - dtype(cfg["origin"][0])
    v = pts[:, 1] - dtype(cfg["origin"][1])
    return np.stack([_poly(u, v, cfg[a], dtype) for a in BIAS_AXES], axis=1)


def _apply_lens_planes(planes, T, cfg):
    """In place: every point moves by Z * delta(X/Z, Y/Z) sideways, kept parallel to the floor."""
    X, Y, Z = planes
    with np.errstate(invalid="ignore", divide="ignore"):
        dx, dy = lens_delta(X / Z, Y / Z, cfg)
    dx *= Z
    dy *= Z                                               # optical offset (dx, dy, 0)
    R = T[:3, :3].astype(np.float32)
    dz_map = R[2, 0] * dx + R[2, 1] * dy                  # its map z component, removed:
    planes[0] += dx - R[2, 0] * dz_map                    # offset - R^T (0, 0, dz_map)
    planes[1] += dy - R[2, 1] * dz_map
    planes[2] -= R[2, 2] * dz_map
    return planes


def apply_hawk_bias_planes(planes, T_map_optical, cfg):
    """In place on xyz planes (3, H, W) in the optical frame: add the bias field (see above)."""
    if not cfg["enabled"]:
        return planes
    T = np.asarray(T_map_optical, dtype=np.float64)
    if cfg["model"] == "lens":
        return _apply_lens_planes(planes, T, cfg)
    R = T[:3, :3].astype(np.float32)
    X, Y, Z = planes
    # the map x and y of each point (only those two enter the field)
    u = R[0, 0] * X + R[0, 1] * Y
    u += R[0, 2] * Z
    u += np.float32(T[0, 3] - cfg["origin"][0])
    v = R[1, 0] * X + R[1, 1] * Y
    v += R[1, 2] * Z
    v += np.float32(T[1, 3] - cfg["origin"][1])
    for axis, coeffs in enumerate(cfg[a] for a in BIAS_AXES):
        if not any(coeffs):
            continue
        d = _poly(u, v, coeffs, np.float32)               # offset along map axis ``axis``
        for k in range(3):                                # optical component k = R[axis, k] * d
            if R[axis, k] != 0.0:
                planes[k] += R[axis, k] * d
    return planes


def apply_hawk_bias(xyz, T_map_optical, cfg):
    """Shift the organized cloud ``xyz`` (H, W, 3, optical frame) by the bias field: in map the
    measured point is true + offset(true) (:func:`hawk_bias_offset`)."""
    if not cfg["enabled"]:
        return xyz
    planes = np.ascontiguousarray(np.moveaxis(np.asarray(xyz, dtype=np.float32), -1, 0))
    apply_hawk_bias_planes(planes, T_map_optical, cfg)
    return np.ascontiguousarray(np.moveaxis(planes, 0, -1))
