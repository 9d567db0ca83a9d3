"""Hawk calibration with marked positions, no ground truth (SPEC §7, §10; issue 11 item 5): the
object is placed on known spots (lab_sim's /lab_sim/place_object, as a lab uses marks on the
floor), Hawk measures each with its own pipeline (uncorrected), and the pairs (commanded spot,
measurement) are stored (:class:`rats_perception.hawk_correction.Calibration`,
config/hawk_calibration.yaml); Hawk fits its correction model from them at start.

The calibration spots are a fixed grid (:data:`CALIBRATION_SPOTS`); test placements come from
:func:`disjoint_placements`, which keeps them at least :data:`MIN_TEST_DISTANCE` away from every
spot, so the two sets are disjoint.
"""
import math
import time

import numpy as np

# (x, y) in map: a 5 x 5 grid, 0.55 m x 0.4 m apart, inside the wall camera's floor view and
# lab.yaml's object region (spots under Rose or on a distractor are refused or unseen, skipped)
CALIBRATION_SPOTS = [(x, y) for y in (0.75, 1.15, 1.55, 1.95, 2.35) for x in (0.9, 1.45, 2.0, 2.55, 3.1)]
MIN_TEST_DISTANCE = 0.15  # m between a test placement and any calibration spot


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


def measure(hawk, color, size, after, n_clouds=3, timeout=10.0):
    """(uncorrected map (x, y) of the object averaged over ``n_clouds`` fresh clouds, the last
    camera pose T_map_cam), or (None, None)."""
    from rats_perception.hawk import locate
    io = hawk.get_io()
    found, T = [], None
    for _ in range(n_clouds):
        cloud, frame, stamp = io.next_cloud(after, timeout)
        if cloud is None:
            return None, None
        after = stamp + 1e-6
        T = io.lookup(hawk.config["map_frame"], frame, stamp, hawk.config["tf_timeout"])
        hit = locate(cloud, T, color, size, hawk.config)
        if hit is not None:
            found.append(hit["xyz"][:2])
    return (np.mean(found, axis=0), T) if found else (None, None)


def summary(calib):
    """Leave-one-out errors (m) of every model on the calibration's own spots: {model: (median, max)}."""
    from rats_perception import hawk_correction as hc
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


def run(spots=None, n_clouds=3, settle=0.5, output=None, log=print):
    """Needs an initialised rospy node and a running lab_sim. Places the object on each spot,
    pairs the commanded spot with Hawk's uncorrected measurement (no ground truth is read),
    saves and returns the :class:`~rats_perception.hawk_correction.Calibration`."""
    import rospy
    import yaml
    from lab_sim.srv import PlaceObject
    from rats_perception import hawk_correction as hc
    from rats_perception.hawk import Hawk, default_calibration_file, load_params

    cfg = load_params()
    cfg["correction"] = "none"
    hawk = Hawk(config=cfg, correction=hc.NoCorrection())
    lab_cfg = rospy.get_param("~lab_config", "")
    if lab_cfg:
        with open(lab_cfg) as f:
            obj = yaml.safe_load(f)["object"]
        color = {"hsv_min": obj["hsv_min"], "hsv_max": obj["hsv_max"]}
        size = obj["size"]
    else:
        color = rospy.get_param("~color", {"hsv_min": [310.0, 0.45, 0.55], "hsv_max": [350.0, 1.0, 1.0]})
        size = rospy.get_param("~size", [0.060, 0.018, 0.012])
    rospy.wait_for_service("/lab_sim/place_object", timeout=30.0)
    place = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)
    io = hawk.get_io()
    io.start()
    commanded, measured, T_cam = [], [], None
    try:
        for i, (x, y) in enumerate(spots or CALIBRATION_SPOTS):
            yaw = (0.7 * i) % math.pi - math.pi / 2
            r = place(x, y, yaw)
            if not r.success:
                log("calibrate_hawk: spot (%.2f, %.2f) refused: %s" % (x, y, r.message))
                continue
            t_place = rospy.Time.now().to_sec()
            deadline = time.monotonic() + 10.0 + settle * 5
            while rospy.Time.now().to_sec() < t_place + settle and time.monotonic() < deadline:
                time.sleep(0.01)
            m, T = measure(hawk, color, size, rospy.Time.now().to_sec(), n_clouds)
            if m is None:
                log("calibrate_hawk: spot (%.2f, %.2f): object not seen" % (x, y))
                continue
            T_cam = T
            commanded.append((x, y))
            measured.append(m)
            log("calibrate_hawk: spot %2d (%.2f, %.2f): measured (%.3f, %.3f), off by %.1f cm"
                % (i, x, y, m[0], m[1], 100 * math.hypot(m[0] - x, m[1] - y)))
    finally:
        io.stop()
    if len(measured) < 4:
        raise RuntimeError("only %d usable calibration spots: cannot fit" % len(measured))
    calib = hc.Calibration(commanded, measured, hc.floor_axes(T_cam))
    loo = summary(calib)
    calib.info = {"tool": "calibrate_hawk", "spots": len(commanded), "stamp": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                  "leave_one_out_m": {k: [round(v[0], 4), round(v[1], 4)] for k, v in loo.items()}}
    path = output or cfg.get("calibration_file") or default_calibration_file()
    calib.save(path)
    log("calibrate_hawk: %d spots saved to %s; leave-one-out error (median / max): %s"
        % (len(commanded), path, ", ".join("%s %.1f / %.1f cm" % (k, 100 * a, 100 * b) for k, (a, b) in loo.items())))
    return calib
