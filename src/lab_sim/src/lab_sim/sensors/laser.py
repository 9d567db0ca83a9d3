"""Simulated Hokuyo URG-04LX with pybullet's rayTestBatch (ROS-free except ``to_scan_msg``).

Rays leave the origin of ``laser_link`` in its x-y plane (x forward, y left, REP-103),
``steps`` of them ``increment`` apart, centred on x: angle_min = -(steps-1)/2 * increment,
angle_max = +(steps-1)/2 * increment. Defaults: 682 steps of 2*pi/1024 (0.352 deg), 239.6 deg
span, 0.02..4.0 m, 10 Hz. A ray without a return inside range_max reports +inf (REP-117).
Rays see the collision geometry of the world as it is (window recesses included); hits on the
robot carrying the laser (``ignore_bodies``) are passed through.
"""
import math

import numpy as np
import pybullet as p

from lab_sim.sensors import noise as noise_mod

LASER_DEFAULTS = {
    "fov_deg": 240.0,                 # nominal field (documentation; steps*increment rules)
    "steps": 682,
    "increment_deg": 360.0 / 1024.0,
    "range_min": 0.02,                # m
    "range_max": 4.0,                 # m
    "rate_hz": 10.0,
}
_MAX_PASSES = 6                       # re-casts through ignored bodies


def laser_config(cfg):
    """Validated laser config with derived angle_min, angle_max, angle_increment (rad)."""
    cfg = dict(cfg or {})
    if "angle_increment_deg" in cfg and "increment_deg" not in cfg:
        cfg["increment_deg"] = cfg["angle_increment_deg"]
    out = dict(LASER_DEFAULTS)
    for key in LASER_DEFAULTS:
        if key in cfg:
            out[key] = cfg[key]
    out["steps"] = int(out["steps"])
    for key in ("fov_deg", "increment_deg", "range_min", "range_max", "rate_hz"):
        out[key] = float(out[key])
    if out["steps"] < 1:
        raise ValueError("laser steps must be >= 1, got %r" % out["steps"])
    if not 0.0 <= out["range_min"] < out["range_max"]:
        raise ValueError("laser needs 0 <= range_min < range_max, got %r, %r"
                         % (out["range_min"], out["range_max"]))
    if out["increment_deg"] <= 0.0 or out["rate_hz"] <= 0.0:
        raise ValueError("laser increment_deg and rate_hz must be > 0")
    inc = math.radians(out["increment_deg"])
    half = (out["steps"] - 1) / 2.0 * inc
    if 2.0 * half > 2.0 * math.pi:
        raise ValueError("laser steps * increment exceeds 360 deg")
    out.update(angle_increment=inc, angle_min=-half, angle_max=half,
               scan_time=1.0 / out["rate_hz"])
    out["time_increment"] = out["scan_time"] * (out["increment_deg"] / 360.0)
    for key, val in cfg.items():
        out.setdefault(key, val)
    return out


def scan_angles(cfg):
    """Beam angles (rad), shape (steps,)."""
    return cfg["angle_min"] + cfg["angle_increment"] * np.arange(cfg["steps"], dtype=np.float64)


def _directions(cfg, R):
    a = scan_angles(cfg)
    local = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
    return local @ np.asarray(R, dtype=np.float64).T


def scan(client, T_map_laser, cfg, rng=None, noise_cfg=None, ignore_bodies=()):
    """One scan: ranges (steps,) float32 in m, +inf where nothing is within range_max.

    ``noise_cfg`` (see lab_sim.sensors.noise.laser_config) with a ``rng`` adds range noise
    (mixed returns at edges, the incidence error from each hit's surface normal, random range
    noise, a per-scan bias); with either None the ranges are exact. ``ignore_bodies``: body ids (all links) or
    (body, link) pairs the rays pass through (the laser's own robot).
    """
    if "angle_min" not in cfg:
        cfg = laser_config(cfg)
    T = np.asarray(T_map_laser, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError("T_map_laser must be a finite 4x4 matrix")
    origin = T[:3, 3]
    dirs = _directions(cfg, T[:3, :3])
    rmin, rmax = cfg["range_min"], cfg["range_max"]
    n = dirs.shape[0]
    ranges = np.full(n, np.inf)
    cos_inc = np.ones(n)                   # |cos| of the angle between beam and surface normal
    start_d = np.full(n, rmin)             # distance along the ray where the cast starts
    todo = np.arange(n)
    ignore_body = set(int(b) for b in ignore_bodies if not isinstance(b, (tuple, list)))
    ignore_link = set((int(b[0]), int(b[1])) for b in ignore_bodies if isinstance(b, (tuple, list)))
    aabbs = {}
    for _ in range(_MAX_PASSES):
        if todo.size == 0:
            break
        froms = origin + dirs[todo] * start_d[todo, None]
        tos = origin + dirs[todo] * rmax
        hits = p.rayTestBatch(froms.tolist(), tos.tolist(), numThreads=1,
                              physicsClientId=client)
        body = np.fromiter((h[0] for h in hits), np.int64, len(hits))
        link = np.fromiter((h[1] for h in hits), np.int64, len(hits))
        frac = np.fromiter((h[2] for h in hits), np.float64, len(hits))
        d = start_d[todo] + frac * (rmax - start_d[todo])
        ignored = np.array([b in ignore_body or (b, l) in ignore_link for b, l in zip(body.tolist(), link.tolist())],
                           dtype=bool) if (ignore_body or ignore_link) else np.zeros(len(hits), dtype=bool)
        hit = (body >= 0) & ~ignored
        if hit.any():
            k = todo[hit]
            normals = np.array([hits[i][4] for i in np.flatnonzero(hit)], dtype=np.float64)
            ranges[k] = d[hit]
            cos_inc[k] = np.abs(np.einsum("ij,ij->i", dirs[k], normals))
        again = []
        for i in np.flatnonzero((body >= 0) & ignored):
            # continue behind the ignored link: from where the ray leaves its AABB (a ray
            # starting just inside a shape reports it again at fraction 0)
            k = todo[i]
            nxt = max(d[i], _aabb_exit(client, int(body[i]), int(link[i]), origin, dirs[k], aabbs)) + 1e-3
            if nxt < rmax:
                start_d[k] = nxt
                again.append(k)
        todo = np.asarray(again, dtype=np.int64)
    if noise_cfg is not None and rng is not None:
        valid = np.isfinite(ranges)
        ranges = noise_mod.add_laser_noise(ranges, rng, noise_cfg, valid, cos_inc)
    return ranges.astype(np.float32)


def _aabb_exit(client, body, link, origin, direction, cache):
    """Distance along the ray at which it leaves the AABB of (body, link); 0 if it misses."""
    key = (body, link)
    if key not in cache:
        lo, hi = p.getAABB(body, link, physicsClientId=client)
        cache[key] = (np.asarray(lo), np.asarray(hi))
    lo, hi = cache[key]
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (lo - origin) / direction
        t2 = (hi - origin) / direction
    t_far = np.where(direction != 0, np.maximum(t1, t2), np.inf)
    inside = (direction != 0) | ((origin >= lo) & (origin <= hi))
    if not np.all(inside):
        return 0.0
    t_exit = float(np.min(t_far))
    return t_exit if np.isfinite(t_exit) else 0.0


def to_scan_msg(ranges, cfg, frame_id, stamp):
    """sensor_msgs/LaserScan with the Hokuyo geometry of ``cfg``."""
    from sensor_msgs.msg import LaserScan
    msg = LaserScan()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.angle_min = cfg["angle_min"]
    msg.angle_max = cfg["angle_max"]
    msg.angle_increment = cfg["angle_increment"]
    msg.time_increment = cfg["time_increment"]
    msg.scan_time = cfg["scan_time"]
    msg.range_min = cfg["range_min"]
    msg.range_max = cfg["range_max"]
    msg.ranges = np.asarray(ranges, dtype=np.float32).tolist()
    return msg
