"""Hawk calibration with marked positions, no ground truth (SPEC §7, §10; issue 11 item 5): the
object is put on known spots by hand (lab_sim's /lab_sim/place_object_by_hand: a few mm off the
mark, as a person puts it on marks on the floor; the fit knows only the marks), Hawk measures each with its own pipeline (uncorrected), and the pairs (commanded spot,
measurement) are stored (:class:`rats_perception.hawk_correction.Calibration`,
config/hawk_calibration.yaml); Hawk fits its correction model from them at start.

The calibration spots are a fixed grid (:data:`CALIBRATION_SPOTS`); test placements come from
:func:`disjoint_placements`, which keeps them at least :data:`MIN_TEST_DISTANCE` away from every
spot, so the two sets are disjoint.

A spot Hawk cannot see properly is skipped and reported, never fitted (:func:`collect`): one the
camera's depth does not reach or that something stands in front of (:func:`spot_view`; in the lab
Rose's start pose covers one spot of the grid), and one whose measurements are not one steady
object near the spot (:func:`check_measurement`: seen in most of its clouds, a small spread, an
offset a bias field can explain). The loop takes its I/O as arguments (``place``, ``wait``, Hawk's ``io``),
so it runs without ROS in the unit tests; :func:`calibrate` fits and stores the result.
``rosrun rats_lab calibrate_hawk`` (``rats_lab.ros_io.calibrate_hawk``) wires it to the lab's
placement service.
"""
import math
import time

import numpy as np

from rats_perception import hawk_correction as hc
from rats_perception.hawk import default_calibration_file, locate

# (x, y) in map: a 5 x 5 grid, 0.55 m x 0.4 m apart, inside the wall camera's floor view and
# lab.yaml's object region (spots under Rose or on a distractor are refused or unseen, skipped)
CALIBRATION_SPOTS = [(x, y) for y in (0.75, 1.15, 1.55, 1.95, 2.35) for x in (0.9, 1.45, 2.0, 2.55, 3.1)]
MIN_TEST_DISTANCE = 0.15  # m between a test placement and any calibration spot

# What collect() accepts as a measurement of a spot (keyword arguments of collect / run, and the
# calibrate_hawk node's private params of the same names)
CHECKS = {
    "max_offset": 0.25,        # m: measured vs commanded; the lab's uncorrected bias is 3-16 cm
    "max_spread": 0.02,        # m: largest distance of one cloud's measurement from their mean
    "occlusion_margin": 0.08,  # m: depth along the ray to the spot ending this much short of it = occluded
    "view_cone_deg": 0.5,      # deg: half-angle of the rays around the spot's direction judged
}


def disjoint_placements(rng, n, x_range=(0.8, 3.2), y_range=(0.7, 2.3), keep_away=(), keep_away_radius=0.2,
                    exclude_boxes=(), spots=None, max_tries=100000):
    """``n`` seeded placements (x, y, yaw) in the region, each ≥ :data:`MIN_TEST_DISTANCE` from
    every calibration spot, ≥ ``keep_away_radius`` from the ``keep_away`` points (e.g.
    distractors), outside ``exclude_boxes`` ((cx, cy, half_x, half_y), e.g. where Rose stands)."""
    spots = np.asarray(spots if spots is not None else CALIBRATION_SPOTS, dtype=float)
    out = []
    for _ in range(max_tries):
        if len(out) >= n:
            break
        x, y = rng.uniform(*x_range), rng.uniform(*y_range)
        yaw = rng.uniform(-math.pi / 2, math.pi / 2)
        if np.min(np.hypot(spots[:, 0] - x, spots[:, 1] - y)) < MIN_TEST_DISTANCE:
            continue
        if any(math.hypot(x - a, y - b) < keep_away_radius for a, b in keep_away):
            continue
        if any(abs(x - cx) < hx and abs(y - cy) < hy for cx, cy, hx, hy in exclude_boxes):
            continue
        out.append((x, y, yaw))
    if len(out) < n:
        raise ValueError("only %d of %d test placements fit the region and exclusions" % (len(out), n))
    return out


def cloud_xyz(cloud):
    """(N, 3) float points of a cloud as Hawk receives it (a structured PointCloud2 view or an
    (..., 6) float array), in the camera frame."""
    a = np.asarray(cloud)
    if a.dtype.names:
        a = a.reshape(-1)
        return np.stack([a["x"], a["y"], a["z"]], axis=1).astype(float)
    return a.reshape(-1, a.shape[-1])[:, :3].astype(float)


def spot_view(cloud, T_map_cam, xy, occlusion_margin=CHECKS["occlusion_margin"],
              view_cone_deg=CHECKS["view_cone_deg"], min_rays=5):
    """How the camera sees the floor spot ``xy`` (map) in one of its clouds, without ground truth:
    ``(status, detail)``, status ``"visible"``, ``"out of view"`` (fewer than ``min_rays`` depth
    readings within ``view_cone_deg`` of the spot's direction: outside the image or the depth
    range) or ``"occluded"`` (a tenth of those readings or more end ``occlusion_margin`` or more
    short of the spot: something stands in front of it, e.g. Rose). The object on the spot is
    lower than the margin; the lab's bias field moves points parallel to the floor, so the floor's
    depth along a ray stays where it is."""
    T = np.asarray(T_map_cam, dtype=float)
    p = T[:3, :3].T @ (np.array([xy[0], xy[1], 0.0]) - T[:3, 3])  # the spot in the camera frame
    r_spot = float(np.linalg.norm(p))
    if p[2] <= 0 or r_spot <= 0:
        return "out of view", "behind the camera"
    q = cloud_xyz(cloud)
    q = q[np.all(np.isfinite(q), axis=1)]
    r = np.linalg.norm(q, axis=1)
    ok = r > 0
    q, r = q[ok], r[ok]
    cone = (q @ (p / r_spot)) >= r * math.cos(math.radians(view_cone_deg))
    ranges = r[cone]
    if len(ranges) < min_rays:
        return "out of view", "%d depth readings along the ray to the spot (%.2f m away)" % (len(ranges), r_spot)
    near = float(np.quantile(ranges, 0.1))
    if r_spot - near >= occlusion_margin:
        return "occluded", ("the depth along the ray ends at %.2f m, %.0f cm before the spot (%.2f m away)"
                            % (near, 100 * (r_spot - near), r_spot))
    return "visible", "depth %.2f m along the ray, the spot %.2f m away" % (float(np.median(ranges)), r_spot)


def check_measurement(hits, xy, n_clouds, clouds=None, max_offset=CHECKS["max_offset"],
                      max_spread=CHECKS["max_spread"]):
    """Why the per-cloud measurements ``hits`` ((x, y) each, map) of the spot ``xy`` cannot be
    fitted (a sentence), or None when they can: ``n_clouds`` of them at least, from at most twice
    as many ``clouds`` (default: as many as hits; a spot seen in a minority of its clouds is
    doubtful), each within ``max_spread`` of their mean, the mean within ``max_offset`` of the spot."""
    clouds = len(hits) if clouds is None else int(clouds)
    if len(hits) < n_clouds or 2 * len(hits) < clouds:
        return "object seen in %d of %d clouds (%d needed, in most of them)" % (len(hits), clouds, n_clouds)
    h = np.asarray(hits, dtype=float).reshape(-1, 2)
    m = h.mean(axis=0)
    spread = float(np.max(np.hypot(*(h - m).T)))
    if spread > max_spread:
        return "measurements spread over %.1f cm (at most %.1f cm)" % (100 * spread, 100 * max_spread)
    off = math.hypot(m[0] - xy[0], m[1] - xy[1])
    if off > max_offset:
        return ("measured %.1f cm from the spot, more than a bias explains (at most %.0f cm): not the object "
                "placed there" % (100 * off, 100 * max_offset))
    return None


def measure(hawk, color, size, after, n_clouds=3, timeout=10.0, max_clouds=None):
    """Hawk's uncorrected look at the object, as find_obj looks: ``n_clouds`` detections from at
    most ``max_clouds`` clouds (default Hawk's ``max_clouds``; depth noise can hide the object in
    one). dict(hits = [(x, y) map per cloud it was found in], clouds (received), T (the last
    camera pose T_map_cam), cloud (the last cloud))."""
    io = hawk.get_io()
    out = {"hits": [], "clouds": 0, "T": None, "cloud": None}
    n_max = max(n_clouds, int(hawk.config["max_clouds"] if max_clouds is None else max_clouds))
    for _ in range(n_max):
        if len(out["hits"]) >= n_clouds:
            break
        cloud, frame, stamp = io.next_cloud(after, timeout)
        if cloud is None:
            break
        after = stamp + 1e-6
        out["clouds"] += 1
        out["T"] = io.lookup(hawk.config["map_frame"], frame, stamp, hawk.config["tf_timeout"])
        out["cloud"] = cloud
        hit = locate(cloud, out["T"], color, size, hawk.config)
        if hit is not None:
            out["hits"].append(np.asarray(hit["xyz"][:2], dtype=float))
    return out


def collect(spots, place, wait, hawk, color, size, n_clouds=3, log=print, **checks):
    """Place the object on each spot and measure it (ROS-free: ``place(x, y, yaw)`` → (ok,
    message), ``wait()`` → the time from which clouds count once the object lies still, Hawk's
    io for clouds and tf). Returns (commanded, measured, T_map_cam, skipped) with skipped =
    [{spot, reason}] for every spot refused, out of view, occluded or not measured steadily
    (:func:`spot_view`, :func:`check_measurement`; ``checks`` override :data:`CHECKS`)."""
    lim = dict(CHECKS, **checks)
    unknown = set(checks) - set(CHECKS)
    if unknown:
        raise ValueError("unknown calibration check(s): %s" % ", ".join(sorted(unknown)))
    commanded, measured, skipped, T_cam = [], [], [], None
    timeout = float(hawk.config["cloud_timeout"])
    io = hawk.get_io()
    io.start()
    try:
        for i, (x, y) in enumerate(spots):
            def skip(reason):
                skipped.append({"spot": [float(x), float(y)], "reason": reason})
                log("calibrate_hawk: spot %2d (%.2f, %.2f) skipped: %s" % (i, x, y, reason))

            ok, msg = place(x, y, (0.7 * i) % math.pi - math.pi / 2)
            if not ok:
                skip("refused: %s" % msg)
                continue
            obs = measure(hawk, color, size, wait(), n_clouds, timeout)
            if obs["clouds"] == 0:
                skip("no cloud within %.0f s (~cloud_timeout)" % timeout)
                continue
            view, detail = spot_view(obs["cloud"], obs["T"], (x, y), lim["occlusion_margin"], lim["view_cone_deg"])
            if view != "visible":
                skip("%s: %s" % (view, detail))
                continue
            why = check_measurement(obs["hits"], (x, y), n_clouds, obs["clouds"], lim["max_offset"], lim["max_spread"])
            if why:
                skip(why)
                continue
            m = np.mean(obs["hits"], axis=0)
            T_cam = obs["T"]
            commanded.append((x, y))
            measured.append(m)
            log("calibrate_hawk: spot %2d (%.2f, %.2f): measured (%.3f, %.3f), off by %.1f cm"
                % (i, x, y, m[0], m[1], 100 * math.hypot(m[0] - x, m[1] - y)))
    finally:
        io.stop()
    return commanded, measured, T_cam, skipped


def summary(calib):
    """Leave-one-out errors (m) of every model on the calibration's own spots: {model: (median, max)}."""
    out = {}
    n = len(calib.commanded)
    for kind in hc.MODELS:
        errs = []
        for k in range(n):
            keep = np.arange(n) != k
            try:
                model = hc.fit_correction(kind, calib.measured[keep], calib.commanded[keep], calib.axes)
            except ValueError:
                break
            errs.append(float(hc.residuals(model, calib.measured[k:k + 1], calib.commanded[k:k + 1])[0]))
        if errs:
            out[kind] = (float(np.median(errs)), float(np.max(errs)))
    return out


def calibrate(place, wait, hawk, color, size, spots=None, n_clouds=3, output=None, log=print, **checks):
    """Places the object on each spot (``place(x, y, yaw) -> (ok, message)``, ``wait() -> stamp``),
    pairs the commanded spot with Hawk's uncorrected measurement (no ground truth is read), skips
    and reports the spots it cannot see (:func:`collect`), saves and returns the
    :class:`~rats_perception.hawk_correction.Calibration` (``info["skipped"]`` lists them)."""
    commanded, measured, T_cam, skipped = collect(spots or CALIBRATION_SPOTS, place, wait, hawk, color, size,
                                                  n_clouds, log, **checks)
    if len(measured) < 4:
        raise RuntimeError("only %d usable calibration spots: cannot fit (skipped: %s)"
                           % (len(measured), "; ".join("(%.2f, %.2f) %s" % (tuple(s["spot"]) + (s["reason"],))
                                                       for s in skipped) or "none"))
    calib = hc.Calibration(commanded, measured, hc.floor_axes(T_cam))
    loo = summary(calib)
    calib.info = {"tool": "calibrate_hawk", "spots": len(commanded),
                  "stamp": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "skipped": skipped,
                  "leave_one_out_m": {k: [round(v[0], 4), round(v[1], 4)] for k, v in loo.items()}}
    path = output or hawk.config.get("calibration_file") or default_calibration_file()
    calib.save(path)
    log("calibrate_hawk: %d spots saved to %s (%d skipped); leave-one-out error (median / max): %s"
        % (len(commanded), path, len(skipped),
           ", ".join("%s %.1f / %.1f cm" % (k, 100 * a, 100 * b) for k, (a, b) in loo.items())))
    return calib
