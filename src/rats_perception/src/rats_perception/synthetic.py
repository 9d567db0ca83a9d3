"""Synthetic RGB-D clouds by ray casting (tests and the bench; no simulator, no ROS).

A pinhole camera (REP-103 optical frame: z forward, x right, y down) looks at a floor (z = 0 in
the world) with boxes standing on it. Each pixel's ray hits the nearest surface; the result is an
organized (H, W, 6) float32 cloud ``x y z r g b`` in the camera frame, NaN where the ray misses or
the depth lies outside [near, far]. Optional axial depth noise σ(z) = a + b (z − z0)² (Kinect class).
"""
import math

import numpy as np

FLOOR_RGB = (115, 115, 120)


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def looking_down_rotation(pitch, yaw=0.0):
    """World-from-optical rotation of a camera pitched down by ``pitch`` (rad) whose view axis,
    for ``yaw`` = 0, points along world +y (the wall camera); ``yaw`` turns it about world z."""
    c, s = math.cos(pitch), math.sin(pitch)
    z = np.array([0.0, c, -s])
    x = np.array([1.0, 0.0, 0.0])
    y = np.cross(z, x)
    r = np.column_stack([x, y, z])
    return rot_z(yaw) @ r


class Box:
    """An axis-aligned-in-yaw box on the floor: centre (x, y) in the world, yaw, size (l, w, h)."""

    def __init__(self, x, y, yaw, size, rgb, z0=0.0):
        self.x, self.y, self.yaw = float(x), float(y), float(yaw)
        self.size = tuple(float(v) for v in size)
        self.rgb = tuple(int(v) for v in rgb)
        self.z0 = float(z0)

    @property
    def center(self):
        return np.array([self.x, self.y, self.z0 + self.size[2] / 2.0])


def _hit_box(box, origin, dirs):
    """Ray parameter t of the hit with ``box`` (inf where missed); rays in world coordinates."""
    r = rot_z(box.yaw)
    o = r.T @ (origin - box.center)
    d = dirs @ r  # each row: R^T d
    half = np.array(box.size) / 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1.0 / d
        t1 = (-half - o) * inv
        t2 = (half - o) * inv
    tmin = np.nanmax(np.minimum(t1, t2), axis=1)
    tmax = np.nanmin(np.maximum(t1, t2), axis=1)
    hit = (tmax >= tmin) & (tmax > 0)
    t = np.where(hit, np.where(tmin > 0, tmin, np.inf), np.inf)
    return t


def render(cam_xyz, cam_rot, boxes=(), width=640, height=480, hfov_deg=58.0, near=0.5, far=3.5,
           noise=None, seed=0, floor=True, rgb_jitter=0):
    """Organized (H, W, 6) float32 cloud in the camera's optical frame.

    ``cam_rot``: world-from-optical rotation (3×3). ``noise``: None or (a, b, z0) for
    σ(z) = a + b (z − z0)² along the ray. ``rgb_jitter``: uniform ± colour noise (0–255 units).
    """
    rng = np.random.default_rng(seed)
    fx = (width / 2.0) / math.tan(math.radians(hfov_deg) / 2.0)
    u, v = np.meshgrid(np.arange(width) + 0.5 - width / 2.0, np.arange(height) + 0.5 - height / 2.0)
    rays_c = np.stack([u / fx, v / fx, np.ones_like(u)], axis=-1).reshape(-1, 3)
    origin = np.asarray(cam_xyz, dtype=float)
    cam_rot = np.asarray(cam_rot, dtype=float)
    dirs = rays_c @ cam_rot.T  # world directions (not unit: z_cam component 1 -> t is depth)
    n = dirs.shape[0]
    t_best = np.full(n, np.inf)
    rgb = np.zeros((n, 3))
    if floor:
        with np.errstate(divide="ignore", invalid="ignore"):
            t_floor = -origin[2] / dirs[:, 2]
        t_floor = np.where((t_floor > 0) & np.isfinite(t_floor), t_floor, np.inf)
        sel = t_floor < t_best
        t_best[sel] = t_floor[sel]
        rgb[sel] = FLOOR_RGB
    for box in boxes:
        t = _hit_box(box, origin, dirs)
        sel = t < t_best
        t_best[sel] = t[sel]
        rgb[sel] = box.rgb
    depth = t_best  # rays_c has z = 1, so t is the optical z
    valid = np.isfinite(depth) & (depth >= near) & (depth <= far)
    if noise is not None:
        a, b, z0 = noise
        sigma = a + b * (depth - z0) ** 2
        depth = np.where(valid, depth + rng.standard_normal(n) * np.where(valid, sigma, 0.0), depth)
    pts = rays_c * depth[:, None]
    if rgb_jitter:
        rgb = np.clip(rgb + rng.uniform(-rgb_jitter, rgb_jitter, rgb.shape), 0, 255)
    out = np.empty((n, 6), dtype=np.float32)
    out[:, :3] = pts
    out[:, 3:] = np.round(rgb)
    out[~valid, :3] = np.nan
    return out.reshape(height, width, 6)


def make_pointcloud2(cloud, frame_id="camera", stamp=None):
    """A sensor_msgs/PointCloud2 of an (H, W, 6) cloud, packed as lab_sim's cameras pack theirs
    (ros_helpers.clouds.to_cloud_msg: openni2 layout, point_step 32, x y z at 0/4/8, rgb at 16)."""
    from ros_helpers.clouds import to_cloud_msg
    cloud = np.asarray(cloud, dtype=np.float32)
    rgb = np.clip(np.round(np.nan_to_num(cloud[..., 3:6])), 0, 255).astype(np.uint8)
    return to_cloud_msg(cloud[..., :3], rgb, frame_id, stamp)


def world_to_camera(cam_xyz, cam_rot, p):
    """World point(s) → camera optical frame."""
    return (np.asarray(p, dtype=float) - np.asarray(cam_xyz, dtype=float)) @ np.asarray(cam_rot, dtype=float)


def lab_walls(recesses=((1.0, 2.0), (3.0, 4.0)), depth=0.15, size=(5.0, 4.0)):
    """Wall segments of the default lab (SPEC §2): north wall y = 0 with recesses, east wall x = 0."""
    segs, x = [], 0.0
    for a, b in recesses:
        segs += [((x, 0.0), (a, 0.0)), ((a, 0.0), (a, -depth)), ((a, -depth), (b, -depth)), ((b, -depth), (b, 0.0))]
        x = b
    segs.append(((x, 0.0), (size[0], 0.0)))
    segs.append(((0.0, 0.0), (0.0, size[1])))
    return segs


def scan_2d(segments, pose, fov_deg=240.0, steps=682, range_max=4.0, sigma_rel=0.0, clip_rel=0.03, seed=0):
    """A laser scan against 2-D segments from ``pose`` = (x, y, yaw): points (N, 2) in the laser
    frame (NaN where nothing is hit within ``range_max``), noise σ = sigma_rel · range, clipped."""
    rng = np.random.default_rng(seed)
    x0, y0, yaw = pose
    inc = math.radians(360.0 / 1024.0)
    angles = (np.arange(steps) - (steps - 1) / 2.0) * inc
    angles = angles[np.abs(angles) <= math.radians(fov_deg) / 2.0 + 1e-9]
    d = np.stack([np.cos(angles + yaw), np.sin(angles + yaw)], axis=1)
    best = np.full(len(angles), np.inf)
    for (ax, ay), (bx, by) in segments:
        ex, ey = bx - ax, by - ay
        den = d[:, 0] * ey - d[:, 1] * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = ((ax - x0) * ey - (ay - y0) * ex) / den
            s = ((ax - x0) * d[:, 1] - (ay - y0) * d[:, 0]) / den
        ok = np.isfinite(t) & (t > 0) & (s >= 0) & (s <= 1)
        best = np.where(ok & (t < best), t, best)
    r = np.where(best <= range_max, best, np.nan)
    if sigma_rel:
        e = np.clip(rng.standard_normal(len(r)) * sigma_rel, -clip_rel, clip_rel)
        r = r * (1.0 + e)
    return np.stack([r * np.cos(angles), r * np.sin(angles)], axis=1)
