#!/usr/bin/env python3
"""Rose's localization bench: move_base with ~localizer fused vs thesis, lab_sim noise on.

Seeded moves across the thesis' six equivalence classes of base motion (SPEC §9: X-short,
X-long, X-short+Y-short, X-long+Y-short, X-short+Y-long, X-long+Y-long along Rose's own base
axes; short < 0.5 m), 4 per class by default. Every move starts from the start pose after
/lab_sim/reset (seed = --seed + move index, so both methods meet the same slip). Per move:
final position error of move_base from ground truth, the estimate's error, and raw odometry's
error over the move (|odometry − truth|, what the thesis called η). Goal: ≤ 2 cm in every move
with fused; the named peer is the thesis' method (thesis hardware: η up to 31 cm; wall and
window row confused in its run 9).

The script starts its own master on a free loopback port per method (sim.launch + rats_youbot's
youbot.launch with rose only), ends it by PID.

Run: make bench   (or: source devel/setup.bash; .venv/bin/python bench/localization_bench.py [--per-class 4])
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools"))
from _results import Emitter, sized  # noqa: E402
from ros_helpers.processes import free_port, stop_group as stop  # noqa: E402

GOAL_M = 0.02
CLASSES = [("X-short", "s", None), ("X-long", "l", None), ("X-short+Y-short", "s", "s"),
           ("X-long+Y-short", "l", "s"), ("X-short+Y-long", "s", "l"), ("X-long+Y-long", "l", "l")]
SHORT, LONG = (0.15, 0.45), (0.6, 1.1)


def plan_moves(per_class, seed, lab_map):
    """[(class, (x, y) target in map)] from the start pose, every target reachable."""
    from rats_youbot.localization import compose
    rng = np.random.default_rng(seed)
    start = lab_map.start
    out = []
    for name, ax, ay in CLASSES:
        n = 0
        while n < per_class:
            bx = rng.uniform(*(SHORT if ax == "s" else LONG)) * rng.choice([-1, 1])
            by = 0.0 if ay is None else rng.uniform(*(SHORT if ay == "s" else LONG)) * rng.choice([-1, 1])
            x, y, _ = compose(start, (bx, by, 0.0))
            if (lab_map.check_pose(x, y, start[2], None, 0.05) is None
                    and lab_map.check_path(start[:2], (x, y), start[2], None, 0.05) is None):
                out.append((name, (round(x, 3), round(y, 3))))
                n += 1
    return out


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def run_method(method, moves, seed, rtf):
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1")
    log = tempfile.NamedTemporaryFile(prefix="localization_bench_%s_" % method, suffix=".log", delete=False)
    launch = subprocess.Popen(["roslaunch", "-p", str(port), os.path.join(ROOT, "src/lab_sim/launch/sim.launch"),
                               os.path.join(ROOT, "src/rats_youbot/launch/youbot.launch"), "noise:=true",
                               "seed:=%d" % seed, "real_time_factor:=%s" % rtf, "dummy:=false",
                               "base_guard:=false", "inactivity_timeout:=0", "localization:=%s" % method],
                              env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    rows = []
    try:
        os.environ.update(env)
        import rospy
        from lab_sim.srv import Reset
        from lab_sim.testing import LabClient
        from ros_helpers.processes import wait_until
        from rats import RatsError
        from rats.ros_io.client import RatsClient
        from rats_youbot.localization import between, compose
        rospy.init_node("localization_bench", disable_signals=True)
        lab = LabClient("rose")
        if not wait_until(lambda: lab.odom.msg is not None and lab.truth.msg is not None, 90.0):
            print("no odometry / ground truth from lab_sim (log %s)" % log.name)
            return rows
        rospy.wait_for_service("/lab_sim/reset", timeout=60.0)
        reset = rospy.ServiceProxy("/lab_sim/reset", Reset)
        client = RatsClient(connect_timeout=30.0)
        wait_until(lambda: _answers(client), 60.0)

        def truth():
            m = lab.truth.get()
            return (m.pose.position.x, m.pose.position.y, yaw_of(m.pose.orientation))

        def odom():
            m = lab.odom.get()
            return (m.pose.pose.position.x, m.pose.pose.position.y, yaw_of(m.pose.pose.orientation))

        def sim_sleep(s):
            t0 = rospy.get_time()
            wait_until(lambda: rospy.get_time() > t0 + s, 10.0 + 3 * s)

        for i, (cls, (x, y)) in enumerate(moves):
            reset(seed=seed + i)
            sim_sleep(1.0)          # odometry back at its origin, a few scans at the start pose
            t0, o0 = truth(), odom()
            w0 = time.monotonic()
            try:
                res = client.call("rose", "move_base", {"x": x, "y": y}, timeout=180.0)
                err = ""
            except RatsError as e:
                res, err = {}, "%s" % e
            wall = time.monotonic() - w0
            sim_sleep(0.3)
            t1, o1 = truth(), odom()
            loc = client.call("rose", "loc", {}, timeout=10.0)
            odo_end = compose(t0, between(o0, o1))
            row = {"cls": cls, "target": (x, y), "final": math.hypot(t1[0] - x, t1[1] - y),
                   "estimate": math.hypot(loc["x"] - t1[0], loc["y"] - t1[1]),
                   "odometry": math.hypot(odo_end[0] - t1[0], odo_end[1] - t1[1]),
                   "eta": (odo_end[0] - t1[0], odo_end[1] - t1[1]),
                   "moves": res.get("moves", 0), "wall": wall, "error": err}
            rows.append(row)
            print("%-7s %2d %-16s target (%.3f, %.3f): final error %5.1f cm, estimate %5.1f cm, odometry %5.1f cm "
                  "(eta %+5.1f, %+5.1f cm), %d moves, %.1f s%s"
                  % (method, i + 1, cls, x, y, row["final"] * 100, row["estimate"] * 100, row["odometry"] * 100,
                     row["eta"][0] * 100, row["eta"][1] * 100, row["moves"], wall, "  " + err if err else ""),
                  flush=True)
        return rows
    finally:
        stop(launch)
        log.close()


def _answers(client):
    from rats import RatsError
    try:
        client.call("rose", "loc", {}, timeout=5.0)
        return True
    except RatsError:
        return False


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--per-class", type=int, default=sized(4, 1))
    ap.add_argument("--seed", type=int, default=11)
    ap.add_argument("--real-time-factor", default="1.0")
    ap.add_argument("--methods", default="fused,thesis")
    ap.add_argument("--one", default="", help=argparse.SUPPRESS)      # internal: METHOD:JSON_OUT
    args = ap.parse_args()
    from rats_youbot.base_map import LabMap
    lab_map = LabMap.load(os.path.join(ROOT, "src/rats_youbot/config/lab_map.yaml"))
    moves = plan_moves(args.per_class, args.seed, lab_map)
    if args.one:                # one method in this process (rospy joins one master per process)
        method, out = args.one.split(":", 1)
        with open(out, "w") as f:
            json.dump(run_method(method, moves, args.seed, args.real_time_factor), f)
        return 0
    results = {}
    for method in args.methods.split(","):
        out = tempfile.NamedTemporaryFile(prefix="localization_bench_", suffix=".json", delete=False).name
        subprocess.run([sys.executable, os.path.abspath(__file__), "--per-class", str(args.per_class), "--seed",
                        str(args.seed), "--real-time-factor", args.real_time_factor, "--one", "%s:%s" % (method, out)],
                       timeout=1500)
        try:
            with open(out) as f:
                results[method] = json.load(f)
        except (OSError, ValueError):
            results[method] = []
        finally:
            os.unlink(out)
    print()
    print("Rose move_base, lab_sim noise on, %d moves from the start pose (seed %d):" % (len(moves), args.seed))
    print("  %-16s %-7s %23s %23s %23s" % ("class", "method", "final error med/max cm", "estimate med/max cm",
                                          "odometry med/max cm"))
    for cls, _, _ in CLASSES:
        for method, rows in results.items():
            r = [x for x in rows if x["cls"] == cls]
            if not r:
                continue
            f, e, o = (np.array([x[k] for x in r]) * 100 for k in ("final", "estimate", "odometry"))
            print("  %-16s %-7s %11.1f / %5.1f %17.1f / %5.1f %17.1f / %5.1f"
                  % (cls, method, np.median(f), f.max(), np.median(e), e.max(), np.median(o), o.max()))
    ok = True
    for method, rows in results.items():
        if not rows:
            ok = False
            continue
        f = np.array([x["final"] for x in rows])
        fails = sum(1 for x in rows if x["error"])
        print("  %-7s all: final error median %.1f cm, max %.1f cm; %d of %d within %.0f cm; %d failed moves"
              % (method, np.median(f) * 100, f.max() * 100, int(np.sum(f <= GOAL_M)), len(f), GOAL_M * 100, fails))
    res = Emitter("localization_bench", moves=len(moves), seed=args.seed, real_time_factor=args.real_time_factor)
    if "fused" in results and "thesis" in results and results["fused"] and results["thesis"]:
        ff = np.array([x["final"] for x in results["fused"]])
        ft = np.array([x["final"] for x in results["thesis"]])
        print("  fused / thesis: median final error ratio %.2f, max ratio %.2f"
              % (np.median(ff) / max(np.median(ft), 1e-9), ff.max() / max(ft.max(), 1e-9)))
        res("move_base final error, fused, median", 100 * np.median(ff), "cm", peer="the thesis' method",
            peer_value=100 * np.median(ft), ratio=np.median(ff) / max(np.median(ft), 1e-9), ratio_of="ours / peer")
        res("move_base final error, fused, max", 100 * ff.max(), "cm", peer="the thesis' method",
            peer_value=100 * ft.max(), ratio=ff.max() / max(ft.max(), 1e-9), ratio_of="ours / peer")
    if "fused" in results:
        rows = results["fused"]
        met = bool(rows) and all(x["final"] <= GOAL_M and not x["error"] for x in rows)
        print("  goal (fused <= %.0f cm in every move) %s" % (GOAL_M * 100, "met" if met else "MISSED"))
        res("moves of fused within %.0f cm" % (GOAL_M * 100),
            sum(1 for x in rows if x["final"] <= GOAL_M and not x["error"]), "moves",
            goal="all %d" % len(moves), met=met)
        if rows:
            o = 100 * max(x["odometry"] for x in rows)
            res("raw odometry error over a move, max (fused runs)", o, "cm", peer="the thesis' hardware, eta_y max",
                peer_value=31.4, ratio=o / 31.4, ratio_of="lab_sim / thesis")
        ok = ok and met
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
