"""Hawk calibration against a lab with known placements (SPEC §7, §10): place the object at
known spots (lab_sim's /lab_sim/place_object, as a lab calibrates with marked positions), measure
it with Hawk's own pipeline (uncorrected), read the true pose only to fit the bias model, store
the model in config/hawk_calibration.yaml.

The calibration spots are a fixed grid; tests use seeded random placements (a different set).
"""
import math
import time

import numpy as np

# (x, y) in map inside the wall camera's floor view and lab.yaml's object region
CALIBRATION_SPOTS = [(x, y) for y in (0.8, 1.5, 2.2) for x in (0.9, 1.6, 2.4, 3.1)]


def measure(hawk, color, size, after, n_clouds=3, timeout=10.0):
    """Uncorrected map (x, y) of the object averaged over ``n_clouds`` fresh clouds, or None."""
    from rats_perception.hawk import locate
    io = hawk.get_io()
    found = []
    for _ in range(n_clouds):
        cloud, frame, stamp = io.next_cloud(after, timeout)
        if cloud is None:
            return None
        after = stamp + 1e-6
        T = io.lookup(hawk.config["map_frame"], frame, stamp, hawk.config["tf_timeout"])
        hit = locate(cloud, T, color, size, hawk.config)
        if hit is not None:
            found.append(hit["xyz"][:2])
    return np.mean(found, axis=0) if found else None


def run(spots=None, n_clouds=3, settle=0.5, output=None, log=print):
    """Needs an initialised rospy node and a running lab_sim. Returns the fitted BiasModel."""
    import rospy
    import yaml
    from geometry_msgs.msg import PoseStamped
    from lab_sim.srv import PlaceObject
    from rats_perception.hawk import BiasModel, Hawk, default_calibration_file
    from rats_perception.hawk import load_params

    cfg = load_params()
    cfg["use_calibration"] = False
    hawk = Hawk(config=cfg, bias_model=BiasModel())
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
    truth = {}

    def gt_cb(m):
        truth["msg"] = m
    sub = rospy.Subscriber("/lab_sim/ground_truth/object", PoseStamped, gt_cb, queue_size=1)
    io = hawk.get_io()
    io.start()
    measured, true = [], []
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
            m = measure(hawk, color, size, rospy.Time.now().to_sec(), n_clouds)
            gt = truth.get("msg")
            if m is None or gt is None:
                log("calibrate_hawk: spot (%.2f, %.2f): object not seen" % (x, y))
                continue
            tx, ty = gt.pose.position.x, gt.pose.position.y
            measured.append(m)
            true.append((tx, ty))
            log("calibrate_hawk: spot %2d (%.2f, %.2f): measured (%.3f, %.3f), error %.1f cm"
                % (i, tx, ty, m[0], m[1], 100 * math.hypot(m[0] - tx, m[1] - ty)))
    finally:
        io.stop()
        sub.unregister()
    if len(measured) < 4:
        raise RuntimeError("only %d usable calibration spots: cannot fit" % len(measured))
    model = BiasModel.fit(np.array(measured), np.array(true))
    path = output or cfg.get("calibration_file") or default_calibration_file()
    model.save(path)
    log("calibrate_hawk: %d spots, rms %.1f cm -> %.1f cm (max %.1f cm), saved %s"
        % (model.info["placements"], 100 * model.info["rms_before_m"], 100 * model.info["rms_after_m"],
           100 * model.info["max_after_m"], path))
    return model
