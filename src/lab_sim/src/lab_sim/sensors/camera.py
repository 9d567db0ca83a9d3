"""Simulated depth+RGB camera (ASUS XTion class) on pybullet, ROS-free.

Pipeline: ``render(client, T_map_optical, cfg)`` renders one RGB + depth image with pybullet
(the eglRenderer plugin when it loads, else TinyRenderer), linearises the OpenGL depth buffer
to metric depth z (m along the optical axis), back-projects every pixel to XYZ in the camera's
REP-103 optical frame (x right, y down, z forward) and returns an organized (H, W, 3) float32
cloud with NaN where there is no return or z lies outside [near, far], plus the (H, W, 3) uint8
colour image.

Pinhole model (square pixels, principal point in the image centre):
    fx = fy = (W / 2) / tan(hfov / 2),  cx = (W - 1) / 2,  cy = (H - 1) / 2   (pixel units)
    x = (u - cx) / fx * z,  y = (v - cy) / fy * z   for pixel column u, row v (row 0 = top).
640x480 at 58 deg horizontal gives 45.1 deg vertical, the XTion's figures.

``to_cloud_msg`` (:mod:`ros_helpers.clouds`) packs the arrays like openni2 / depth_image_proc's
registered cloud (point_step 32, x y z rgb).
"""
import logging
import math
import pkgutil

import numpy as np
import pybullet as p


_LOG = logging.getLogger(__name__)

EGL = "egl"      # eglRenderer plugin (DIRECT, headless OpenGL; Mesa llvmpipe here)
GUI = "gui"      # the pybullet GUI's own OpenGL renderer
TINY = "tiny"    # TinyRenderer (CPU), the fallback

CAMERA_DEFAULTS = {
    "width": 640,
    "height": 480,
    "hfov_deg": 58.0,
    "near": 0.8,       # m, no return nearer than this (XTion)
    "far": 3.5,        # m, no return beyond this
    "rate_hz": 5.0,    # frame interval: frames captured per second of sim time
    "latency_s": 0.0,  # s (sim), a frame is published this long after its capture (its stamp)
}
# OpenGL near clipping plane (m): nearer geometry is not drawn at all (so it cannot occlude).
# The depth buffer of the EGL renderer here (Mesa llvmpipe) has 16 bits: the depth step is
# z^2 / near_clip * 2^-16, i.e. +-0.9 mm at 3.5 m with 0.1 m, +-0.3 mm with 0.3 m (TinyRenderer
# has float depth: exact). ``near_clip`` in a camera's config overrides it (the wall camera uses
# 0.3 m: nothing is that close to it; the gripper camera keeps 0.1 m so its fingers occlude).
NEAR_CLIP = 0.1
FAR_MARGIN = 0.5       # m, OpenGL far plane = far + FAR_MARGIN

# TinyRenderer's pixel (u, v) sits half a pixel off the OpenGL pixel centre: measured on an
# oblique, rolled view of a plane, back-projecting with (cx + 0.5, cy - 0.5) puts every point
# on the plane within 0.005 mm (with the plain centre: up to 1.4 mm). EGL needs no offset.
TINY_PIXEL_OFFSET = (0.5, -0.5)

# per pybullet client: EGL or TINY (set up once per physics server)
_renderers = {}


def _warn(msg):
    _LOG.warning(msg)   # lab_sim's ROS side forwards the "lab_sim" logger to rosconsole


def _info(msg):
    _LOG.info(msg)


def camera_config(cfg):
    """Validated camera config (dict) with derived intrinsics fx, fy, cx, cy (pixels)."""
    cfg = dict(cfg or {})
    out = dict(CAMERA_DEFAULTS)
    for key in CAMERA_DEFAULTS:
        if key in cfg:
            out[key] = cfg[key]
    out["width"] = int(out["width"])
    out["height"] = int(out["height"])
    for key in ("hfov_deg", "near", "far", "rate_hz", "latency_s"):
        out[key] = float(out[key])
    if out["width"] <= 0 or out["height"] <= 0:
        raise ValueError("camera width/height must be positive, got %dx%d"
                         % (out["width"], out["height"]))
    if not 0.0 < out["hfov_deg"] < 180.0:
        raise ValueError("camera hfov_deg must be in (0, 180), got %r" % out["hfov_deg"])
    if not 0.0 < out["near"] < out["far"]:
        raise ValueError("camera needs 0 < near < far, got near=%r far=%r"
                         % (out["near"], out["far"]))
    if out["rate_hz"] <= 0.0:
        raise ValueError("camera rate_hz must be > 0, got %r" % out["rate_hz"])
    if not 0.0 <= out["latency_s"] <= 10.0:
        raise ValueError("camera latency_s must be in [0, 10] s, got %r" % out["latency_s"])
    fx = (out["width"] / 2.0) / math.tan(math.radians(out["hfov_deg"]) / 2.0)
    out.update(fx=fx, fy=fx, cx=(out["width"] - 1) / 2.0, cy=(out["height"] - 1) / 2.0)
    out["vfov_deg"] = math.degrees(2.0 * math.atan((out["height"] / 2.0) / out["fy"]))
    out["near_clip"] = float(cfg.get("near_clip", min(NEAR_CLIP, 0.5 * out["near"])))
    if not 0.0 < out["near_clip"] <= out["near"]:
        raise ValueError("camera near_clip must be in (0, near], got %r" % out["near_clip"])
    out["far_clip"] = out["far"] + FAR_MARGIN
    # keep extra keys (position/orientation of a fixed camera, etc.)
    for key, val in cfg.items():
        out.setdefault(key, val)
    return out


# --- renderer ----------------------------------------------------------------------------------

def init_renderer(client, prefer_egl=True):
    """Call right after ``pybullet.connect``, BEFORE any body is created: the eglRenderer plugin
    only draws visual shapes created after it was loaded. Loads the plugin (DIRECT) or uses the
    GUI's OpenGL renderer (GUI); falls back to TinyRenderer (logged). Returns EGL, GUI or TINY.
    """
    _renderers.pop(client, None)    # a new connection may reuse a disconnected client's id
    return setup_renderer(client, prefer_egl)


def setup_renderer(client, prefer_egl=True):
    """The renderer of ``client`` (EGL, GUI or TINY), set up on first use (see init_renderer).

    If the client already has bodies and no renderer was set up before they were created, the
    eglRenderer plugin would render an empty scene, so TinyRenderer is used (logged).
    """
    if client in _renderers:
        return _renderers[client]
    kind = TINY
    try:
        method = p.getConnectionInfo(physicsClientId=client).get("connectionMethod")
    except p.error:
        method = None
    if prefer_egl and method == p.GUI:
        kind = GUI
        _info("lab_sim cameras: rendering with the pybullet GUI's OpenGL renderer")
    elif prefer_egl and p.getNumBodies(physicsClientId=client) > 0:
        _warn("lab_sim cameras: the world was built before the eglRenderer plugin was loaded "
              "(it would render nothing); using TinyRenderer. Call "
              "lab_sim.sensors.camera.init_renderer(client) right after pybullet.connect.")
    elif prefer_egl:
        try:
            loader = pkgutil.get_loader("eglRenderer")
            if loader is None:
                raise RuntimeError("python module eglRenderer not found")
            plugin = p.loadPlugin(loader.get_filename(), "_eglRendererPlugin",
                                  physicsClientId=client)
            if plugin < 0:
                raise RuntimeError("pybullet.loadPlugin returned %d" % plugin)
            kind = EGL
            _info("lab_sim cameras: rendering with pybullet's eglRenderer plugin")
        except Exception as exc:  # noqa: BLE001 - any failure means: use TinyRenderer
            _warn("lab_sim cameras: eglRenderer plugin unavailable (%s); falling back to "
                  "TinyRenderer (about 2x slower)" % exc)
    else:
        _info("lab_sim cameras: rendering with TinyRenderer")
    _renderers[client] = kind
    return kind


def forget_renderer(client):
    """Drop the cached renderer choice for ``client`` (call after pybullet.disconnect)."""
    _renderers.pop(client, None)


def renderer_of(client):
    return _renderers.get(client)


# --- geometry ----------------------------------------------------------------------------------

_OPTICAL_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])   # GL camera: x right, y up, z backwards


def view_matrix(T_map_optical):
    """pybullet view matrix (16 floats, column-major) for an optical-frame pose in map."""
    T = np.asarray(T_map_optical, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError("T_map_optical must be a finite 4x4 matrix, got shape %s" % (T.shape,))
    V = np.linalg.inv(T @ _OPTICAL_TO_GL)
    return V.T.reshape(-1).tolist()


def projection_matrix(cfg):
    """OpenGL projection (16 floats, column-major) matching the pinhole intrinsics of ``cfg``."""
    n, f = cfg["near_clip"], cfg["far_clip"]
    W, H = cfg["width"], cfg["height"]
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * cfg["fx"] / W
    P[1, 1] = 2.0 * cfg["fy"] / H
    P[2, 2] = -(f + n) / (f - n)
    P[2, 3] = -2.0 * f * n / (f - n)
    P[3, 2] = -1.0
    return P.T.reshape(-1).tolist()


def linearize_depth(buf, near_clip, far_clip):
    """OpenGL depth buffer values in [0, 1] -> metric depth z (m) along the optical axis."""
    buf = np.asarray(buf)
    dtype = np.float32 if buf.dtype == np.float32 else np.float64
    f, n = dtype(far_clip), dtype(near_clip)
    return (f * n) / (f - (f - n) * buf)


def pixel_rays(cfg):
    """(2, H, W) float32 of (x/z, y/z) for every pixel (cached per intrinsics)."""
    key = (cfg["width"], cfg["height"], cfg["fx"], cfg["fy"], cfg["cx"], cfg["cy"])
    rays = _ray_cache.get(key)
    if rays is None:
        u = (np.arange(cfg["width"], dtype=np.float64) - cfg["cx"]) / cfg["fx"]
        v = (np.arange(cfg["height"], dtype=np.float64) - cfg["cy"]) / cfg["fy"]
        rays = np.empty((2, cfg["height"], cfg["width"]), dtype=np.float32)
        rays[0] = u[None, :]
        rays[1] = v[:, None]
        _ray_cache[key] = rays
    return rays


_ray_cache = {}


def backproject_planes(z, cfg):
    """Metric depth (H, W) -> XYZ as three planes (3, H, W) float32 in the optical frame.

    Pixels with z outside [near, far] (or not finite) become NaN.
    """
    z = np.asarray(z, dtype=np.float32)
    rays = pixel_rays(cfg)
    planes = np.empty((3,) + z.shape, dtype=np.float32)
    zz = planes[2]
    zz[...] = z
    zz[~((z >= cfg["near"]) & (z <= cfg["far"]))] = np.nan     # also catches inf / NaN
    np.multiply(rays[0], zz, out=planes[0])
    np.multiply(rays[1], zz, out=planes[1])
    return planes


def planes_to_xyz(planes):
    """(3, H, W) planes -> contiguous (H, W, 3) float32."""
    return np.ascontiguousarray(np.moveaxis(planes, 0, -1))


def xyz_to_planes(xyz):
    """(H, W, 3) -> contiguous (3, H, W) float32 planes."""
    return np.ascontiguousarray(np.moveaxis(np.asarray(xyz, dtype=np.float32), -1, 0))


def backproject(z, cfg):
    """Metric depth (H, W) -> organized XYZ (H, W, 3) float32 in the optical frame (NaN outside
    [near, far])."""
    return planes_to_xyz(backproject_planes(z, cfg))


def render_images(client, T_map_optical, cfg):
    """Render with pybullet: (rgb uint8 (H, W, 3), metric depth z float32 (H, W); no return = inf,
    renderer kind used)."""
    kind = setup_renderer(client)
    W, H = cfg["width"], cfg["height"]
    renderer = p.ER_TINY_RENDERER if kind == TINY else p.ER_BULLET_HARDWARE_OPENGL
    try:
        img = p.getCameraImage(W, H, view_matrix(T_map_optical), projection_matrix(cfg),
                               renderer=renderer, flags=p.ER_NO_SEGMENTATION_MASK,
                               shadow=0, physicsClientId=client)
    except p.error as exc:
        if kind == TINY:
            raise
        _warn("lab_sim cameras: eglRenderer failed (%s); falling back to TinyRenderer" % exc)
        _renderers[client] = TINY
        img = p.getCameraImage(W, H, view_matrix(T_map_optical), projection_matrix(cfg),
                               renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK,
                               shadow=0, physicsClientId=client)
    rgba = np.asarray(img[2], dtype=np.uint8).reshape(H, W, 4)
    buf = np.asarray(img[3], dtype=np.float32).reshape(H, W)
    z = linearize_depth(buf, cfg["near_clip"], cfg["far_clip"])
    z[buf >= np.float32(1.0 - 1e-7)] = np.inf          # background: nothing between the clip planes
    return np.ascontiguousarray(rgba[..., :3]), z, _renderers[client]


def render_planes(client, T_map_optical, cfg):
    """One frame as (xyz planes (3, H, W) float32 in the optical frame, rgb uint8 (H, W, 3))."""
    if "fx" not in cfg:
        cfg = camera_config(cfg)
    rgb, z, kind = render_images(client, T_map_optical, cfg)
    if kind == TINY:
        cfg = dict(cfg, cx=cfg["cx"] + TINY_PIXEL_OFFSET[0], cy=cfg["cy"] + TINY_PIXEL_OFFSET[1])
    return backproject_planes(z, cfg), rgb


def render(client, T_map_optical, cfg):
    """One frame: (xyz float32 (H, W, 3) in the optical frame, NaN = no return; rgb uint8 (H, W, 3)).

    ``cfg`` is a camera config dict (raw lab.yaml block or ``camera_config``'s output).
    """
    planes, rgb = render_planes(client, T_map_optical, cfg)
    return planes_to_xyz(planes), rgb
