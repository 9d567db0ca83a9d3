#!/usr/bin/env python3
"""lab_sim fidelity: the simulated lab beside the thesis' table 4 (issue 11 item 6).

Noise on (seeded), the default lab, the thesis' own pipelines where it had them:

- eta_x / eta_y per equivalence class (4 runs each, like the thesis): Rose driven through
  cmd_vel the thesis' way (per-axis speed from the distance, t = d / v, lab_sim.base.
  thesis_schedule), then odometry minus ground truth along each commanded axis (the thesis:
  odometry minus laser; eta_x > 0 = odometry ahead, eta_y < 0 = behind);
- the laser's wall distances after each run with the thesis' method (RANSAC lines, assigned to
  the east / north wall by the known yaw, the candidate within 5 cm of odometry with the most
  inliers) minus the truth;
- gamma: the Hawk's object position on seeded floor spots (raw pipeline, and with each Hawk
  correction model rats_perception offers, when it offers them) minus the truth;
- the Eye's top-surface centre in rose/arm_link_0 (arm in candle, object placed in view) minus
  the truth.

Each figure with its ratio to the thesis' median and maximum (config/thesis_table4.yaml of
lab_sim). Goal: the thesis-pipeline figures within x1.5 of the thesis' medians.
The script starts its own master on a free loopback port (sim.launch) and ends it by PID.

Run: make bench   (or: source devel/setup.bash; .venv/bin/python bench/fidelity.py [--seed 1])
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import yaml

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))
from ros_helpers.processes import free_port, stop_group as stop  # noqa: E402
from _results import Emitter, sized  # noqa: E402

SHORT, LONG = (0.2, 0.45), (0.6, 1.0)     # m: the thesis' short (< 0.5 m) and long moves
GOAL_RATIO = 1.5


def thesis_table():
    import rospkg
    path = os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "thesis_table4.yaml")
    with open(path) as f:
        return yaml.safe_load(f)


def class_move(cls, rng):
    """Base-frame (dx, dy) of one move of the class: away from the start pose's walls (base -x =
    map +x, base -y = map +y into the room, the default lab with Rose facing the east wall)."""
    d = {}
    for part in cls.split("+"):
        lo, hi = SHORT if part.endswith("short") else LONG
        d[part[0]] = -float(rng.uniform(lo, hi))
    return d.get("X", 0.0), d.get("Y", 0.0)


def yaw_of(q):
    return 2.0 * math.atan2(q.z, q.w)


def pose3(p):
    return p.position.x, p.position.y, yaw_of(p.orientation)


def in_frame(ref, pose):
    dx, dy = pose[0] - ref[0], pose[1] - ref[1]
    c, s = math.cos(ref[2]), math.sin(ref[2])
    return c * dx + s * dy, -s * dx + c * dy, math.atan2(math.sin(pose[2] - ref[2]), math.cos(pose[2] - ref[2]))


def matrix(tr):
    from ros_helpers.transforms import transform_matrix
    t, q = tr.transform.translation, tr.transform.rotation
    return transform_matrix((t.x, t.y, t.z), (q.x, q.y, q.z, q.w))


def row(name, values, ref_med, ref_max, unit="cm"):
    v = np.abs(np.asarray(values, dtype=float))
    if v.size == 0:
        return "  %-34s %s" % (name, "no data")
    med, mx = float(np.median(v)), float(np.max(v))
    rm = "%5.2f" % (med / ref_med) if ref_med else "    -"
    rx = "%5.2f" % (mx / ref_max) if ref_max else "    -"
    refs = ("%6.1f %6.1f" % (ref_med, ref_max)) if ref_med else "     -      -"
    return "  %-34s %6.1f %6.1f   %s   x%s  x%s  %s (n=%d)" % (name, med, mx, refs, rm, rx, unit, v.size)


def emit_row(out, name, values, ref_med, unit="cm", in_goal=False):
    """The result line of one row: the median of |values| vs the thesis' median."""
    v = np.abs(np.asarray(values, dtype=float))
    med = float(np.median(v)) if v.size else None
    ratio = med / ref_med if (med is not None and ref_med) else None
    out(name + " (median |value|)", med, unit, peer="thesis table 4 median" if ref_med else None,
        peer_value=ref_med, ratio=ratio, ratio_of="ours / thesis" if ref_med else None,
        goal="within x%.1f" % GOAL_RATIO if in_goal else None,
        met=(ratio is not None and 1.0 / GOAL_RATIO <= ratio <= GOAL_RATIO) if in_goal else None,
        conditions={"n": int(v.size)})


class Lab:
    """The running lab through its topics and services (lab_sim.testing)."""

    def __init__(self):
        import rospy
        import tf2_ros
        from lab_sim.srv import PlaceObject, Reset
        from lab_sim.testing import LabClient, Latest, SimClock
        from ros_helpers.processes import wait_until
        from geometry_msgs.msg import PoseStamped
        from sensor_msgs.msg import LaserScan
        self.rospy, self.wait_until = rospy, wait_until
        self.clock = SimClock()
        self.rose = LabClient("rose")
        if not self.rose.connected(90.0):
            raise RuntimeError("lab_sim did not come up")
        rospy.wait_for_service("/lab_sim/reset", 60.0)
        self.reset = rospy.ServiceProxy("/lab_sim/reset", Reset)
        self.place = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)
        self.obj = Latest("/lab_sim/ground_truth/object", PoseStamped)
        self.scan = Latest("/rose/scan", LaserScan)
        self.tf = tf2_ros.Buffer()
        self.tfl = tf2_ros.TransformListener(self.tf)

    def lookup(self, target, source, stamp=None):
        t = self.rospy.Time(0) if stamp is None else self.rospy.Time.from_sec(stamp)
        try:
            return matrix(self.tf.lookup_transform(target, source, t, self.rospy.Duration(5.0)))
        except Exception:  # noqa: BLE001 - an old stamp fell out of the buffer: the latest
            return matrix(self.tf.lookup_transform(target, source, self.rospy.Time(0), self.rospy.Duration(5.0)))

    def drive(self, legs):
        for twist, seconds in legs:
            self.rose.drive(*twist)
            if not self.clock.sleep(seconds):
                raise RuntimeError("sim time stalled")
        self.rose.drive(0.0, 0.0, 0.0)
        self.clock.sleep(0.5)

    def fresh(self, latest, after, timeout=30.0):
        ok = self.wait_until(lambda: latest.msg is not None and latest.msg.header.stamp.to_sec() > after, timeout)
        return latest.msg if ok else None

    def fresh_cloud(self, topic, after, timeout=30.0):
        from sensor_msgs.msg import PointCloud2
        from lab_sim.testing import Latest
        sub = Latest(topic, PointCloud2)
        try:
            return self.fresh(sub, after, timeout)
        finally:
            sub.sub.unregister()


def thesis_walls(ranges, angles, odo_pred, T_base_laser):
    """The thesis' wall distances (east, north) from one scan (m) or None: RANSAC lines in the
    base frame, assigned by the known yaw (pi: east wall ahead, north wall on the base's left),
    per wall the candidate within 5 cm of the odometry prediction with the most inliers."""
    import rats_perception as rp
    r = np.asarray(ranges, dtype=float)
    ok = np.isfinite(r)
    pts = np.stack([r[ok] * np.cos(angles[ok]), r[ok] * np.sin(angles[ok]), np.zeros(ok.sum()), np.ones(ok.sum())])
    base = (T_base_laser @ pts)[:2].T
    lines = rp.fit_lines_2d(base, threshold=0.03, max_lines=6, min_inliers=15)
    out = []
    for normal, pred in ((0.0, odo_pred[0]), (math.pi / 2, odo_pred[1])):
        cand = [l for l in lines if abs(math.atan2(math.sin(l["angle"] - normal), math.cos(l["angle"] - normal)))
                < math.radians(10) and abs(l["distance"] - pred) < 0.05]
        out.append(max(cand, key=lambda l: l["num_inliers"])["distance"] if cand else None)
    return out


def eta_runs(lab, table, seed, runs_per_class, log):
    """eta per class and the laser's wall errors after each run."""
    from lab_sim.base import eta, thesis_schedule
    rng = np.random.default_rng(seed)
    etas = {c: [] for c in table["classes"]}
    walls = {"east": [], "north": []}
    T_base_laser = lab.lookup("rose/base_footprint", "rose/laser_link")
    for cls in table["classes"]:
        for k in range(runs_per_class):
            lab.reset(int(seed * 1000 + len(etas[cls]) + 10 * table["classes"].index(cls)))
            lab.clock.sleep(0.3)
            dx, dy = class_move(cls, rng)
            start = pose3(lab.rose.truth.get().pose)
            lab.drive(thesis_schedule(dx, dy))
            o = lab.rose.odom.get().pose.pose
            odo = (o.position.x, o.position.y, yaw_of(o.orientation))
            truth = pose3(lab.rose.truth.get().pose)
            true = in_frame(start, truth)
            ex, ey = eta(true, odo, dx, dy)
            etas[cls].append((100 * ex, 100 * ey))
            # the laser after the run: wall distances of the base origin (x to the east wall,
            # y to the north wall: base axes point to -map x / -map y at yaw pi)
            t_now = lab.clock.now()
            scan = lab.fresh(lab.scan, t_now)
            if scan is not None:
                angles = scan.angle_min + scan.angle_increment * np.arange(len(scan.ranges))
                c, s = math.cos(start[2]), math.sin(start[2])
                pred_map = (start[0] + c * odo[0] - s * odo[1], start[1] + s * odo[0] + c * odo[1])
                got = thesis_walls(scan.ranges, angles, pred_map, T_base_laser)
                for name, g, want in (("east", got[0], truth[0]), ("north", got[1], truth[1])):
                    if g is not None:
                        walls[name].append(100 * (g - want))
            log("  %-16s run %d: move (%.2f, %.2f) m  eta (%5.1f, %6.1f) cm  walls %s" % (
                cls, k + 1, dx, dy, etas[cls][-1][0], etas[cls][-1][1],
                ", ".join("%s %.1f" % (n, w[-1]) for n, w in walls.items() if w)))
    return etas, walls


def floor_spots(n, rng):
    """Seeded object spots in the Hawk's floor view, disjoint from the calibration spots
    (rats_perception.calibration), clear of Rose's start and the distractors."""
    from rats_perception.calibration import disjoint_placements
    return disjoint_placements(rng, n, keep_away=[(2.6, 1.8), (3.2, 0.9), (0.7, 2.2)],
                               exclude_boxes=[(1.6, 1.2, 0.5, 0.4)])


def hawk_corrections():
    """{name: model with correct(xy)}: the thesis' per-direction linear factors and ours (the
    rats_perception default), fitted from the Hawk's calibration file; {} without one."""
    try:
        from rats_perception import hawk_correction as hc
        from rats_perception.hawk import default_calibration_file
        cal = hc.Calibration.load(default_calibration_file())
    except Exception as exc:  # noqa: BLE001 - no calibration (yet): raw figures only
        print("  (no Hawk correction models: %s)" % exc)
        return {}
    names = ["thesis"] + ([hc.DEFAULT_MODEL] if hc.DEFAULT_MODEL != "thesis" else [])
    return {("ours (%s)" % k if k != "thesis" else k): cal.model(k) for k in names}


def gamma_runs(lab, obj, n, seed, log):
    from rats_perception.hawk import locate
    import rats_perception as rp
    rng = np.random.default_rng(seed + 77)
    models = hawk_corrections()
    out = {"raw": []}
    out.update({m: [] for m in models})
    T = lab.lookup("map", "hawk_rgb_optical_frame")
    lab.reset(seed)
    for x, y, yaw in floor_spots(n, rng):
        if not lab.place(x, y, yaw).success:
            continue
        t0 = lab.clock.now()
        lab.clock.sleep(0.3)
        msg = lab.fresh_cloud("/hawk/depth_registered/points", t0 + 0.2)
        if msg is None:
            continue
        p = lab.obj.get().pose.position
        hit = locate(rp.pointcloud2_to_array(msg), T, obj["color"], obj["size"])
        if hit is None:
            log("  hawk spot (%.2f, %.2f): not found" % (x, y))
            continue
        raw = np.array(hit["xyz"][:2])
        out["raw"].append(100 * float(np.hypot(*(raw - [p.x, p.y]))))
        for name, model in models.items():
            xy = np.asarray(model.correct(raw)).reshape(-1)[:2]
            out[name].append(100 * float(np.hypot(*(xy - [p.x, p.y]))))
        log("  hawk spot (%.2f, %.2f): %s" % (x, y, ", ".join("%s %.1f cm" % (k, v[-1]) for k, v in out.items() if v)))
    return out


def eye_runs(lab, obj, n, seed, log):
    import rats_ik
    import rats_perception as rp
    from lab_sim.testing import ARM_JOINTS, rose_arm_base_from_truth
    from rats_perception.eye import locate_near
    rng = np.random.default_rng(seed + 99)
    lab.reset(seed)
    lab.clock.sleep(0.3)
    if not lab.rose.move_arm(dict(zip(ARM_JOINTS, rats_ik.CANDLE)), timeout=60.0, tol=0.02):
        log("  eye: the arm did not reach candle")
        return []
    lab.clock.sleep(1.0)
    base = lab.rose.truth.get().pose
    T_map_base = np.eye(4)
    bx, by, byaw = pose3(base)
    T_map_base[:2, :2] = [[math.cos(byaw), -math.sin(byaw)], [math.sin(byaw), math.cos(byaw)]]
    T_map_base[:2, 3] = bx, by
    T_map_eye = T_map_base @ lab.lookup("rose/base_footprint", "rose/eye_rgb_optical_frame")
    o, d = T_map_eye[:3, 3], T_map_eye[:3, 2]
    centre = o + d * (-o[2] / d[2])
    T_map_arm = rose_arm_base_from_truth(base)
    errs = []
    for _ in range(n):
        x, y = centre[0] + rng.uniform(-0.05, 0.05), centre[1] + rng.uniform(-0.05, 0.05)
        if not lab.place(float(x), float(y), float(rng.uniform(-math.pi, math.pi))).success:
            continue
        t0 = lab.clock.now()
        msg = lab.fresh_cloud("/rose/eye/depth_registered/points", t0 + 0.05)
        if msg is None:
            continue
        T = lab.lookup("rose/arm_link_0", msg.header.frame_id, msg.header.stamp.to_sec())
        hit = locate_near(rp.pointcloud2_to_array(msg), T, obj["color"], obj["size"])
        p = lab.obj.get().pose.position
        truth = np.linalg.inv(T_map_arm) @ np.array([p.x, p.y, p.z + obj["size"][2] / 2.0, 1.0])
        if hit is None:
            log("  eye spot (%.3f, %.3f): not found" % (x, y))
            continue
        errs.append(1e3 * float(np.linalg.norm(np.asarray(hit["xyz"]) - truth[:3])))
        log("  eye spot (%.3f, %.3f): %.1f mm" % (x, y, errs[-1]))
    return errs


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--runs", type=int, default=sized(4, 1), help="runs per equivalence class (thesis: 4)")
    ap.add_argument("--spots", type=int, default=sized(12, 3), help="Hawk and Eye placements")
    ap.add_argument("--rtf", type=float, default=3.0, help="real_time_factor of the simulator")
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args()
    log = (lambda s: None) if args.quiet else (lambda s: print(s, flush=True))
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1")
    out = tempfile.NamedTemporaryFile(prefix="fidelity_bench_", suffix=".log", delete=False)
    launch = subprocess.Popen(["roslaunch", "-p", str(port), os.path.join(root, "src/lab_sim/launch/sim.launch"),
                               "noise:=true", "seed:=%d" % args.seed, "real_time_factor:=%g" % args.rtf],
                              env=env, stdout=out, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        os.environ.update(env)
        import rospy
        from lab_sim.world import load_config
        rospy.init_node("fidelity_bench", disable_signals=True)
        table = thesis_table()
        cfg = load_config()
        o = cfg["object"]
        obj = {"color": {"hsv_min": o["hsv_min"], "hsv_max": o["hsv_max"]}, "size": o["size"]}
        t0 = time.monotonic()
        lab = Lab()
        log("eta (odometry - truth) per run, driven the thesis' way:")
        etas, walls = eta_runs(lab, table, args.seed, args.runs, log)
        log("gamma (Hawk) per spot:")
        gammas = gamma_runs(lab, obj, args.spots, args.seed, log)
        log("Eye per spot:")
        eye = eye_runs(lab, obj, max(4, args.spots // 2), args.seed, log)
        runs = table["runs"]
        thesis_gamma = [math.hypot(*r["gamma"]) for r in runs]
        print()
        print("lab_sim vs the thesis' table 4 (seed %d, noise on, %d runs per class; %.0f s wall)"
              % (args.seed, args.runs, time.monotonic() - t0))
        print("  %-34s %6s %6s   %6s %6s   %6s %6s" % ("figure (|value|)", "median", "max", "thesis", "thesis",
                                                       "r_med", "r_max"))
        ratios = []
        res = Emitter("fidelity", seed=args.seed, runs_per_class=args.runs, spots=args.spots, rtf=args.rtf)
        for name, vals in gammas.items():
            print(row("gamma Hawk, %s" % name, vals, float(np.median(thesis_gamma)), float(np.max(thesis_gamma))))
            emit_row(res, "gamma Hawk, %s" % name, vals, float(np.median(thesis_gamma)), in_goal=name == "thesis")
            if name == "thesis" and vals:
                ratios.append(("gamma %s" % name, float(np.median(vals)) / float(np.median(thesis_gamma))))
        for cls in table["classes"]:
            th = np.array([r["eta"] for r in runs if r["class"] == cls])
            got = np.array(etas[cls]).reshape(-1, 2)
            print(row("eta_x %s" % cls, got[:, 0], float(np.median(np.abs(th[:, 0]))), float(np.max(np.abs(th[:, 0])))))
            emit_row(res, "eta_x %s" % cls, got[:, 0], float(np.median(np.abs(th[:, 0]))), in_goal=True)
            if got.size:
                ratios.append(("eta_x %s" % cls, float(np.median(np.abs(got[:, 0]))) / float(np.median(np.abs(th[:, 0])))))
            if "Y" in cls:
                print(row("eta_y %s" % cls, got[:, 1], float(np.median(np.abs(th[:, 1]))), float(np.max(np.abs(th[:, 1])))))
                emit_row(res, "eta_y %s" % cls, got[:, 1], float(np.median(np.abs(th[:, 1]))), in_goal=True)
                if got.size:
                    ratios.append(("eta_y %s" % cls, float(np.median(np.abs(got[:, 1]))) / float(np.median(np.abs(th[:, 1])))))
        ref = table["references"]
        print(row("Eye top centre (goal %.0f mm)" % ref["eye_goal_mm"], eye, None, None, unit="mm"))
        emit_row(res, "Eye top centre error", eye, None, unit="mm")
        n_runs = sum(len(v) for v in etas.values())
        for name, vals in walls.items():
            print(row("laser %s wall, thesis method" % name, vals, None, None)
                  + "  no line within 5 cm of odometry in %d of %d runs" % (n_runs - len(vals), n_runs))
            emit_row(res, "laser %s wall, thesis method" % name, vals, None)
        print("  (thesis: %s; eta there is odometry - laser, here odometry - truth)" % ref["laser_note"])
        off = [(n, r) for n, r in ratios if not 1.0 / GOAL_RATIO <= r <= GOAL_RATIO]
        print("  thesis-pipeline medians within x%.1f of the thesis': %d of %d%s" % (
            GOAL_RATIO, len(ratios) - len(off), len(ratios),
            "" if not off else " (outside: %s)" % ", ".join("%s x%.2f" % o for o in off)))
        print("  (eta_x of the combined classes: the thesis' X-short+Y-short lies 1.55 cm above X-short, its\n"
              "   X-long+Y-short 1.45 cm below X-long, though the phase in which x moves is nearly the same motion\n"
              "   in both; no model of the combined phase puts both nearer than x1.36 - see lab_sim's README.\n"
              "   The thesis' medians are of 4 runs, so one seed's 4-run medians are a sample, not a verdict)")
        return 0
    finally:
        stop(launch)
        out.close()


if __name__ == "__main__":
    sys.exit(main())
