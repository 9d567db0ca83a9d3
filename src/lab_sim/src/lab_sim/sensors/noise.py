"""Sensor noise models (ROS-free, numpy only).

Every random function takes a ``numpy.random.Generator`` so that the bridge's seed decides the
noise; the Hawk bias is deterministic (a smooth field whose coefficients live in lab.yaml) so
that a calibration can learn it.

Config blocks (lab.yaml ``noise:``; every key optional, defaults below):

``depth`` (Kinect-class axial noise, applied along each pixel's ray)::

    enabled: true
    sigma_a: 0.0012    # m, sigma at z = z0
    sigma_b: 0.0019    # m, quadratic coefficient: sigma(z) = sigma_a + sigma_b * (z/m - z0)^2
    z0: 0.4            # m

``laser`` (Hokuyo URG-04LX)::

    enabled: true
    sigma_rel: 0.01    # sigma = 1 % of the range
    clip_rel: 0.03     # the error is clipped at 3 % of the range
    bias: 0.0          # m, constant range bias (none unless configured)

``hawk_bias`` (wall camera, position dependent, NOT seeded). Two models:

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

DEPTH_DEFAULTS = {"enabled": True, "sigma_a": 0.0012, "sigma_b": 0.0019, "z0": 0.4}
LASER_DEFAULTS = {"enabled": True, "sigma_rel": 0.01, "clip_rel": 0.03, "bias": 0.0}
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
}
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
    for key in ("sigma_a", "sigma_b", "z0"):
        out[key] = float(out[key])
        if key != "z0" and out[key] < 0:
            raise ValueError("noise.depth.%s must be >= 0, got %r" % (key, out[key]))
    return out


def laser_config(cfg):
    out = _block(cfg, LASER_DEFAULTS, "laser")
    for key in ("sigma_rel", "clip_rel", "bias"):
        out[key] = float(out[key])
    if out["sigma_rel"] < 0 or out["clip_rel"] < 0:
        raise ValueError("noise.laser: sigma_rel and clip_rel must be >= 0")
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
    for axis in BIAS_AXES:
        coeffs = [float(c) for c in (out[axis] or [])]
        if len(coeffs) > N_BIAS_TERMS:
            raise ValueError("noise.hawk_bias.%s: at most %d coefficients [1, u, v, u^2, u*v, v^2]"
                             % (axis, N_BIAS_TERMS))
        out[axis] = coeffs + [0.0] * (N_BIAS_TERMS - len(coeffs))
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
    """sigma(z) in m of the axial depth noise for depth z (m), array or scalar."""
    z = np.asarray(z, dtype=np.float64)
    return cfg["sigma_a"] + cfg["sigma_b"] * (z - cfg["z0"]) ** 2


def add_depth_noise_planes(planes, rng, cfg):
    """In place on xyz planes (3, H, W): axial noise sigma(z), each point moved along its ray."""
    if not cfg["enabled"] or rng is None:
        return planes
    z = planes[2]
    t = z - np.float32(cfg["z0"])
    t *= t
    t *= np.float32(cfg["sigma_b"])
    t += np.float32(cfg["sigma_a"])                      # sigma(z)
    t *= rng.standard_normal(z.shape, dtype=np.float32)  # dz
    with np.errstate(invalid="ignore", divide="ignore"):
        t /= z
    t += np.float32(1.0)                                 # (z + dz) / z
    planes *= t[None]
    return planes


def add_depth_noise(xyz, rng, cfg):
    """Return a copy of the organized cloud ``xyz`` (H, W, 3, optical frame) with axial noise.

    Each point moves along its own ray (x, y, z scale together), so the pixel it belongs to
    stays the same, as in a structured-light camera. NaN points stay NaN.
    """
    if not cfg["enabled"] or rng is None:
        return xyz
    planes = np.ascontiguousarray(np.moveaxis(np.asarray(xyz, dtype=np.float32), -1, 0))
    add_depth_noise_planes(planes, rng, cfg)
    return np.ascontiguousarray(np.moveaxis(planes, 0, -1))


# --- laser -------------------------------------------------------------------------------------

def add_laser_noise(ranges, rng, cfg, valid=None):
    """Range noise: N(0, (sigma_rel*r)^2) clipped at +-clip_rel*r, plus a constant bias.

    ``valid`` (bool array) selects the returns to perturb; by default every finite range.
    """
    ranges = np.asarray(ranges, dtype=np.float64)
    if not cfg["enabled"] or rng is None:
        return ranges
    if valid is None:
        valid = np.isfinite(ranges)
    out = ranges.copy()
    r = ranges[valid]
    err = rng.standard_normal(r.shape) * cfg["sigma_rel"] * r
    lim = cfg["clip_rel"] * r
    out[valid] = r + np.clip(err, -lim, lim) + cfg["bias"]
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
