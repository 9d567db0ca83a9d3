#!/usr/bin/env python3
"""Perception bench (issue 5): the Hawk pipeline on a 640x480 wall-camera cloud.

Figures (medians over repeated runs, one process, whatever else the machine is doing):
  * conversion: rats_perception.pointcloud2_to_array vs sensor_msgs.point_cloud2.read_points
    (goal <= 2 ms);
  * pipeline: convert + floor RANSAC + HSV + Euclidean clusters + boxes + match, rats_perception
    (PCL core) vs the same steps in Open3D 0.20 (goal <= 40 ms and >= 2x faster at equal
    accuracy), with each one's error against the fixture's ground truth.

Scenes (issue 11 item 7: <= 20 ms per 640x480 frame in every scene): the fixture, and two
ray-cast lab.yaml scenes (make_perception_fixture.synthetic) without and with a same-colour
distractor of >= 10 000 points near the camera; ours is timed on each in CPU time of this
process (the core runs on one thread; on the shared machine wall time mostly measures the other
processes), as Hawk calls it: clusters too large to match are rejected before any box is computed
(``max_footprint``), and "describe all" times the same frame without that rejection.

Open3D runs twice: "o3d same steps" uses our plane strategy (RANSAC on an even 5000-point
subsample, HSV before the floor test) so it is the same algorithm; "o3d naive" fits the plane on
every point as Open3D's tutorial does. Open3D uses all cores (OpenMP); the PCL core one thread.
The fixture is bench/fixtures/perception_wall_camera.npz (see make_perception_fixture.py there).
"""
import json
import math
import os
import statistics
import sys
import time

import numpy as np

from _results import Emitter, sized

HERE = os.path.dirname(os.path.abspath(__file__))
FIXTURE = os.path.join(HERE, "fixtures", "perception_wall_camera.npz")
PLANE_T, CLUSTER_T, MIN_PTS, PLANE_SAMPLE = 0.005, 0.02, 30, 5000  # Hawk settings (2 cm clusters at range)
ABS_TOL = 0.012  # m, match_object slack for depth noise at the wall camera's range


def timeit(fn, n, clock=time.perf_counter):
    out, ts = None, []
    for _ in range(n):
        t0 = clock()
        out = fn()
        ts.append(clock() - t0)
    return statistics.median(ts) * 1e3, out


def load():
    f = np.load(FIXTURE)
    from rats_perception.synthetic import make_pointcloud2
    xyzrgb = f["xyzrgb"]
    rgb = xyzrgb[..., 3].view(np.uint32)
    six = np.concatenate([xyzrgb[..., :3], ((rgb >> 16) & 255)[..., None].astype(np.float32),
                          ((rgb >> 8) & 255)[..., None].astype(np.float32), (rgb & 255)[..., None].astype(np.float32)], axis=-1)
    msg = make_pointcloud2(six, "hawk_rgb_optical_frame")
    truth = dict(xy=f["object_xy"], yaw=float(f["object_yaw"]), size=f["object_size"])
    # a lab_sim capture carries the Hawk bias field (lab.yaml); errors are reported after removing
    # it exactly (a perfect calibration), so they measure the detection, equally for both pipelines
    bias = json.loads(str(f["bias_json"])) if "bias_json" in f else {}
    truth["bias_xy"] = bias_at_truth(bias, f["cam_xyz"], f["cam_rot"], truth)
    return msg, f["cam_xyz"], f["cam_rot"], f["hsv_min"].tolist(), f["hsv_max"].tolist(), truth, str(f["source"])


def bias_at_truth(bias, cam_xyz, cam_rot, truth):
    """lab.yaml's Hawk bias (the fixture's copy of noise.hawk_bias) at the object: (dx, dy) in map."""
    if not bias:
        return np.zeros(2)
    from lab_sim.sensors import noise
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = cam_rot, cam_xyz
    p = [[truth["xy"][0], truth["xy"][1], truth["size"][2] / 2.0]]
    return noise.hawk_bias_offset(p, noise.hawk_bias_config(bias), T)[0, :2]


def yaw_err(a, b):
    return abs((a - b + math.pi / 2) % math.pi - math.pi / 2)


def hsv_numpy(rgb):
    r, g, b = rgb[:, 0], rgb[:, 1], rgb[:, 2]
    mx, mn = np.maximum(np.maximum(r, g), b), np.minimum(np.minimum(r, g), b)
    d = mx - mn
    v = mx / 255.0
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(mx > 0, d / mx, 0.0)
        h = np.where(r == mx, (g - b) / d, np.where(g == mx, 2.0 + (b - r) / d, 4.0 + (r - g) / d)) * 60.0
    h = np.where(d > 0, h, 0.0)
    return np.where(h < 0, h + 360.0, h), s, v


def in_range(h, s, v, lo, hi):
    hs = (h >= lo[0]) & (h <= hi[0]) if lo[0] <= hi[0] else (h >= lo[0]) | (h <= hi[0])
    return hs & (s >= lo[1]) & (s <= hi[1]) & (v >= lo[2]) & (v <= hi[2])


def o3d_pipeline(msg, lo, hi, size, subsample):
    import open3d as o3d
    from rats_perception import pointcloud2_to_array, match_object
    arr = pointcloud2_to_array(msg).reshape(-1)
    xyz = np.stack([arr["x"], arr["y"], arr["z"]], axis=1)
    ok = np.isfinite(xyz).all(axis=1)
    xyz = xyz[ok].astype(np.float64)
    rgbu = arr["rgb"].view(np.uint32)[ok]
    rgb = np.stack([(rgbu >> 16) & 255, (rgbu >> 8) & 255, rgbu & 255], axis=1).astype(np.float64)
    colour = in_range(*hsv_numpy(rgb), lo, hi)
    plane_pts = xyz[::max(1, len(xyz) // PLANE_SAMPLE)] if subsample else xyz
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(plane_pts))
    (a, b, c, d), _ = pcd.segment_plane(distance_threshold=PLANE_T, ransac_n=3, num_iterations=200)
    n = np.array([a, b, c]) / np.linalg.norm([a, b, c])
    d /= np.linalg.norm([a, b, c])
    if d < 0:
        n, d = -n, -d
    cand = xyz[colour]
    cand = cand[cand @ n + d > PLANE_T]
    if len(cand) < MIN_PTS:
        return None, []
    cp = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cand))
    labels = np.asarray(cp.cluster_dbscan(eps=CLUSTER_T, min_points=1))
    dets = []
    for k in range(labels.max() + 1 if len(labels) else 0):
        idx = np.flatnonzero(labels == k)
        if len(idx) < MIN_PTS:
            continue
        obb = cp.select_by_index(idx).get_oriented_bounding_box()
        R, ext = np.asarray(obb.R), np.asarray(obb.extent)
        up = int(np.argmax(np.abs(R.T @ n)))
        rest = [i for i in range(3) if i != up]
        rest.sort(key=lambda i: -ext[i])
        dets.append({"center": np.asarray(obb.center), "extent": np.array([ext[rest[0]], ext[rest[1]], ext[up]]),
                     "rotation": R[:, [rest[0], rest[1], up]], "num_points": len(idx)})
    return match_object(dets, size, 0.3, ABS_TOL), dets


def errors(det, cam_xyz, cam_rot, truth):
    from rats_perception import yaw_of
    if det is None:
        return float("nan"), float("nan")
    c = cam_xyz + cam_rot @ det["center"]
    c = c[:2] - truth["bias_xy"]
    return (float(np.hypot(c[0] - truth["xy"][0], c[1] - truth["xy"][1])),
            math.degrees(yaw_err(yaw_of(det["rotation"], cam_rot), truth["yaw"])))


def nearest(dets, cam_xyz, cam_rot, truth):
    """The detection nearest the true object (accuracy of the box itself, whatever the match)."""
    if not dets:
        return None
    return min(dets, key=lambda d: np.linalg.norm((cam_xyz + cam_rot @ d["center"])[:2] - truth["xy"]))


def scenes(lo, hi, size):
    """Our pipeline on the ray-cast lab scene without and with the big same-colour distractor:
    {name: (median ms, colour points, matched?)}. As Hawk calls it (common.locate_object):
    clusters too large to match are not described (max_footprint); "describe all" times the same
    frame without that early rejection."""
    import yaml
    import rats_perception as rp
    sys.path.insert(0, os.path.join(HERE, "fixtures"))
    import make_perception_fixture as mpf
    with open(mpf.LAB) as f:
        lab = yaml.safe_load(f)
    limit = rp.match_footprint_limit(size, 0.3, ABS_TOL)
    out = {}
    for name, big in (("plain", False), ("distractor", True)):
        cloud, _, _, _ = mpf.synthetic(lab, 1, big_distractor=big)
        flat = np.ascontiguousarray(cloud.reshape(-1, 6), dtype=np.float32)
        times = {}
        for mode, max_footprint in (("hawk", limit), ("describe all", None)):
            def run():
                dets, info = rp.detect_objects(flat, lo, hi, PLANE_T, CLUSTER_T, MIN_PTS, max_footprint=max_footprint,
                                               return_info=True)
                return rp.match_object(dets, size, 0.3, ABS_TOL), info

            run()
            # CPU time of this process (the core is one thread): on a shared machine wall time
            # mostly measures the other processes
            times[mode] = timeit(run, sized(40, 10), time.process_time)
        t, (det, info) = times["hawk"]
        t_all, (det_all, _) = times["describe all"]
        same = (det is None) == (det_all is None) and (det is None or np.array_equal(det["center"], det_all["center"]))
        out[name] = (t, info["num_colour"], det is not None)
        print("[perception] scene %-10s (ray-cast lab.yaml%s): %8.2f ms CPU (describe all: %.2f ms, same match: %s), "
              "%6d points of the object's colour, %d cluster(s) rejected early, object %s"
              % (name, ", 0.6 x 0.35 m same-colour box" if big else "", t, t_all, same, info["num_colour"],
                 info["num_rejected"], "matched" if det is not None else "NOT matched"))
    return out


def main():
    import rats_perception as rp
    import sensor_msgs.point_cloud2 as pc2
    msg, cam_xyz, cam_rot, lo, hi, truth, source = load()
    print("[perception] fixture: %s, %dx%d, source=%s%s" % (os.path.relpath(FIXTURE), msg.width, msg.height, source,
          " (ray-cast lab.yaml geometry)" if source == "synthetic" else
          " (lab_sim wall camera; errors after removing lab.yaml's Hawk bias field)"))

    t_conv, _ = timeit(lambda: rp.pointcloud2_to_array(msg), sized(200, 20))
    t_read, pts = timeit(lambda: list(pc2.read_points(msg, field_names=("x", "y", "z", "rgb"), skip_nans=True)), 3)
    out = Emitter("perception_bench", cloud="%dx%d" % (msg.width, msg.height), fixture=source)
    out("PointCloud2 conversion (pointcloud2_to_array)", t_conv, "ms", peer="sensor_msgs read_points",
        peer_value=t_read, ratio=t_read / t_conv, ratio_of="peer / ours", goal="<= 2 ms", met=t_conv <= 2.0)
    print("[perception] conversion  pointcloud2_to_array %8.3f ms | read_points %8.1f ms (%d pts) | ratio %.0fx | goal <= 2 ms: %s"
          % (t_conv, t_read, len(pts), t_read / t_conv, "MET" if t_conv <= 2.0 else "MISSED"))

    def ours():
        dets = rp.detect_objects(rp.pointcloud2_to_array(msg), lo, hi, PLANE_T, CLUSTER_T, MIN_PTS,
                                 max_footprint=rp.match_footprint_limit(truth["size"], 0.3, ABS_TOL))
        return rp.match_object(dets, truth["size"], 0.3, ABS_TOL), dets

    ours()  # warm-up
    t_ours, (det, dets) = timeit(ours, sized(30, 5))  # wall: Open3D below runs on every core
    t_ours_cpu, _ = timeit(ours, sized(30, 5), time.process_time)
    e_ours = errors(det, cam_xyz, cam_rot, truth)
    rows = [("rats_perception (PCL)", t_ours, e_ours, errors(nearest(dets, cam_xyz, cam_rot, truth), cam_xyz, cam_rot, truth))]
    try:
        import open3d  # noqa: F401
        o3d_pipeline(msg, lo, hi, truth["size"], True)  # warm-up
        for name, sub, n in (("o3d same steps", True, sized(10, 3)), ("o3d naive (full plane)", False, sized(3, 1))):
            t, (d, ds) = timeit(lambda: o3d_pipeline(msg, lo, hi, truth["size"], sub), n)
            rows.append((name, t, errors(d, cam_xyz, cam_rot, truth),
                         errors(nearest(ds, cam_xyz, cam_rot, truth), cam_xyz, cam_rot, truth)))
    except ImportError:
        print("[perception] open3d not installed (pip install -r setup/requirements-bench.txt): no peer figures")
    for name, t, (exy, eyaw), (nxy, nyaw) in rows:
        print("[perception] pipeline    %-24s %8.2f ms   matched: xy error %6.1f mm, yaw error %5.2f deg"
              "   | box nearest the truth: %6.1f mm, %5.2f deg" % (name, t, exy * 1e3, eyaw, nxy * 1e3, nyaw))
    out("Hawk pipeline, rats_perception (PCL)", t_ours, "ms", goal="<= 40 ms", met=t_ours <= 40)
    out("Hawk pipeline xy error, rats_perception (matched)", e_ours[0] * 1e3, "mm")
    print("[perception] goal pipeline <= 40 ms: %s (%.1f ms wall, %.1f ms CPU)"
          % ("MET" if t_ours <= 40 else "MISSED", t_ours, t_ours_cpu))
    out("Hawk pipeline per frame (CPU), fixture", t_ours_cpu, "ms", goal="<= 20 ms", met=t_ours_cpu <= 20,
        load_1min=os.getloadavg()[0])
    scene_times = scenes(lo, hi, truth["size"])
    for name, (t, n_colour, matched) in scene_times.items():
        out("Hawk pipeline per frame (CPU), scene %s" % name, t, "ms", goal="<= 20 ms", met=t <= 20 and matched,
            colour_points=n_colour, matched=matched, load_1min=os.getloadavg()[0])
    worst = max([t_ours_cpu] + [t for t, _, _ in scene_times.values()])
    print("[perception] goal <= 20 ms (CPU) per frame in every scene: %s (worst %.1f ms; distractor / plain %.2fx; "
          "load %.1f)" % ("MET" if worst <= 20 else "MISSED", worst,
             scene_times["distractor"][0] / scene_times["plain"][0], os.getloadavg()[0]))
    from rats_perception import synthetic as sy
    scan = sy.scan_2d(sy.lab_walls(), (1.32, 1.2, math.pi), sigma_rel=0.01, seed=1)
    t_lines, lines = timeit(lambda: rp.fit_lines_2d(scan, threshold=0.05, max_lines=4, min_inliers=30), sized(50, 5))
    print("[perception] fit_lines_2d on a 682-step Hokuyo scan (Rose's start pose): %.2f ms, %d lines" % (t_lines, len(lines)))
    out("fit_lines_2d, 682-step Hokuyo scan", t_lines, "ms", lines=len(lines))
    if len(rows) > 1:
        for name, t, (exy, _), (nxy, _) in rows[1:]:
            if math.isnan(e_ours[0]):
                acc = "ours found no match"
            elif math.isnan(exy):
                acc = ("peer's size match failed (its OBB of the noisy cluster is too wide); box nearest the "
                       "truth: ours %.1f mm vs %.1f mm -> %s" % (rows[0][3][0] * 1e3, nxy * 1e3,
                                                                 "equal or better" if rows[0][3][0] <= nxy + 0.002 else "WORSE"))
            else:
                acc = "%.1f mm vs %.1f mm -> %s" % (e_ours[0] * 1e3, exy * 1e3, "equal or better" if e_ours[0] <= exy + 0.002 else "WORSE")
            out("Hawk pipeline time vs %s" % name, t_ours, "ms", peer="Open3D, " + name, peer_value=t,
                ratio=t / t_ours, ratio_of="peer / ours (speed-up)", goal=">= 2x", met=t / t_ours >= 2)
            out("Hawk pipeline xy error vs %s (box nearest the truth)" % name, rows[0][3][0] * 1e3, "mm",
                peer="Open3D, " + name, peer_value=nxy * 1e3, ratio=rows[0][3][0] / nxy if nxy else None,
                ratio_of="ours / peer", goal="<= peer + 2 mm", met=rows[0][3][0] <= nxy + 0.002)
            print("[perception] speed-up vs %-24s %5.2fx (goal >= 2x: %s); accuracy: %s"
                  % (name, t / t_ours, "MET" if t / t_ours >= 2 else "MISSED", acc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
