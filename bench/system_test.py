#!/usr/bin/env python3
"""The thesis' 24-run system test (issue 10 items 4-5, SPEC §9, thesis table 4) in lab_sim.

Each run is the whole tidy-up (`rosrun rats_lab tidy_up`) against a fresh `roslaunch rats_lab
lab.launch` on its own free loopback port: a lab reset, an empty memory file, a fresh core and
fresh members (nothing a run learnt reaches the next one). 4 runs per equivalence class of
Rose's travel (X-short, X-long, X-short+Y-short, X-long+Y-short, X-short+Y-long, X-long+Y-long;
short < 0.5 m along her base axis, bench/fidelity.py's class_move), the object placed from the
seed so that the drive to it is of the run's class (object = start pose + travel + the pickup
standoff, yaw uniform). Per run γ (Hawk, planar error vs truth), η (Rose's move_base odom_error
of the drive, along her base axes as the thesis has it), k_pickup, j, k, ι, t, the final error and
the result (ok | fail1 | fail2 | fail3 with its error code, SPEC §9; `error` = the run produced no
report) go into DIR/system_test.csv, DIR/system_test.md (beside the thesis' table 4) and
DIR/system_test.png; the md adds the handover times per variant (t_parts) against SPEC §8's
formulas and where the time goes (start-up, steps, handover parts, CPU seconds per process); the
wall time and the mean real-time factor are printed.

  bench/system_test.py [--runs 24] [--seed S] [--variant give,take,rendezvous (default: the three cycled)] [--noise on|off]
                       [--pipeline ours|thesis] [--out DIR] [--rtf 0] [--timeout 300]

`--variant a,b,c` cycles the variants over the runs; `--variant-runs N` (1) adds N runs per
variant the main series did not cover, so the handover-time table has all three. `--pipeline
thesis` is lab.launch pipeline:=thesis (the thesis' localization, negotiation and Hawk
correction). `--runs` defaults to 24 (6 under RATS_BENCH_QUICK). The ROS-free parts (placement,
formulas, CSV / markdown) are unit-tested in tests/unit/test_system_test.py.
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, HERE)
from _results import Emitter, sized  # noqa: E402
from fidelity import class_move  # noqa: E402

CLASSES = ("X-short", "X-long", "X-short+Y-short", "X-long+Y-short", "X-short+Y-long", "X-long+Y-long")
VARIANTS = ("give", "take", "rendezvous")
RESULTS = ("ok", "fail1", "fail2", "fail3")
K_EXPECTED = {"give": 4, "take": 5, "rendezvous": 5}        # SPEC §8
THESIS_OK = 14                                               # of 24 (SPEC §9)
IOTA_GOAL_M = 0.01                                           # issue 10: ι < 1 cm in every run
WALL_GOAL_S = 20 * 60.0                                      # issue 10 item 5: 24 runs <= 20 min
# the object in Rose's base frame where the tidy-up's drive brings her: the arm mount ahead of the
# base centre (youbot_lab_description.urdf.ARM_MOUNT_X 0.143 m) + rats_youbot pickup's pickup_spot (0.25, 0) m
STANDOFF = (0.393, 0.0)

# SPEC §8: the handover time of each variant from its parts. In give A holds the object; in take and
# rendezvous A is the receiver. near_X is X's linear approach, near_X_retreat its linear retreat (the
# formula's second near_X): the handover logs each under its own key (rats_youbot.handover).
FORMULAS = {
    "give": "move_A + move_B + near_B + close_B + open_A + near_B_retreat + max(move_A, move_B)",
    "take": "move_A + move_B + near_B + close_A + open_B + near_A_retreat + max(move_A, move_B)",
    "rendezvous": "max(move_A + near_A, move_B + near_B) + close_A + open_B + near_A_retreat + max(move_A, move_B)",
}
CSV_COLUMNS = ("run", "class", "variant", "pipeline", "noise", "seed", "lab_seed", "travel_x", "travel_y",
               "object_x", "object_y", "object_yaw", "start_x", "start_y", "result", "error_code", "error_message",
               "gamma_cm", "eta_x_cm", "eta_y_cm", "k_pickup", "j", "k", "iota_cm", "t_s", "t_sim_s", "rtf",
               "t_handover_s", "t_formula_s", "final_error_cm", "wall_s", "startup_s", "teardown_s", "t_parts",
               "steps", "cpu")


# ---- placement (ROS-free) ---------------------------------------------------------------------------
def class_counts(runs, classes=CLASSES):
    """Runs per class: as even as possible, the first classes get the remainder (24 -> 4 each)."""
    n = len(classes)
    return [runs // n + (1 if i < runs % n else 0) for i in range(n)]


def compose(pose, local):
    """(x, y) in map of ``local`` (x, y) in the frame of ``pose`` (x, y, yaw)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return pose[0] + c * local[0] - s * local[1], pose[1] + s * local[0] + c * local[1]


def lab_config(path=None):
    import yaml
    with open(path or os.path.join(ROOT, "src", "lab_sim", "config", "lab.yaml")) as f:
        return yaml.safe_load(f)


def _segment_distance(p, a, b):
    a, b, p = np.asarray(a, float), np.asarray(b, float), np.asarray(p, float)
    d = b - a
    t = 0.0 if not d.any() else float(np.clip(np.dot(p - a, d) / np.dot(d, d), 0.0, 1.0))
    return float(np.linalg.norm(a + t * d - p))


class LabGeometry:
    """What a run's placement must respect, from lab.yaml: the room, Dummy's table, the distractors,
    the Hawk's floor view (the object must be in it) and the laser's range (both walls seen)."""

    ROSE_HALF = (0.29, 0.19)   # m: half the youBot base's length and width
    CLEAR = 0.15               # m: free space around Rose's footprint (walls, table, boxes)
    VIEW_MARGIN_PX = 40        # the object this far inside the Hawk's image
    VIEW_DEPTH = (0.9, 3.2)    # m: inside the XTion's usable 0.8-3.5 m

    def __init__(self, cfg):
        from lab_sim.sensors.ros_io import pose_from_config   # numpy only, no ROS
        self.room = [float(v) for v in cfg["room"]["size"]]
        t = cfg["table"]
        self.table = ([float(v) for v in t["center"]], [float(v) for v in t["size"]])
        self.boxes = [(float(d["xy"][0]), float(d["xy"][1])) for d in cfg.get("distractors", [])]
        self.dummy = [float(v) for v in cfg["robots"]["dummy"]["arm_base"]["xyz"][:2]]
        self.laser_range = float(cfg["laser"]["range_max"])
        cam = cfg["cameras"]["hawk"]
        self.T_cam_map = np.linalg.inv(pose_from_config(cam))
        self.size = (int(cam["width"]), int(cam["height"]))
        self.f = 0.5 * self.size[0] / math.tan(math.radians(float(cam["hfov_deg"])) / 2.0)
        self.yaw = float(cfg["robots"]["rose"]["base"]["yaw"])

    def in_view(self, x, y):
        p = self.T_cam_map @ np.array([x, y, 0.0, 1.0])
        if p[2] <= 0 or not self.VIEW_DEPTH[0] <= np.linalg.norm(p[:3]) <= self.VIEW_DEPTH[1]:
            return False
        u, v = self.f * p[0] / p[2] + self.size[0] / 2.0, self.f * p[1] / p[2] + self.size[1] / 2.0
        m = self.VIEW_MARGIN_PX
        return m <= u <= self.size[0] - m and m <= v <= self.size[1] - m

    def base_ok(self, x, y):
        """Rose's base at (x, y) with the lab's yaw: inside the room, off the table, both walls in range."""
        c, s = abs(math.cos(self.yaw)), abs(math.sin(self.yaw))
        hx = c * self.ROSE_HALF[0] + s * self.ROSE_HALF[1] + self.CLEAR
        hy = s * self.ROSE_HALF[0] + c * self.ROSE_HALF[1] + self.CLEAR
        if not (hx <= x <= self.room[0] - hx and hy <= y <= self.room[1] - hy):
            return False
        (tx, ty), (sx, sy) = self.table
        if abs(x - tx) < sx / 2 + hx and abs(y - ty) < sy / 2 + hy:
            return False
        return max(x, y) + self.ROSE_HALF[0] < self.laser_range   # the east and north walls in range

    def path_ok(self, a, b):
        """Rose's straight drive from a to b misses every box on the floor."""
        reach = math.hypot(*self.ROSE_HALF) + self.CLEAR
        return all(_segment_distance(p, a, b) > reach for p in self.boxes)


def place_run(cls, rng, geo, standoff=STANDOFF, tries=2000):
    """One run of class ``cls``: (travel (dx, dy) in Rose's base frame, start (x, y, yaw), object
    (x, y, yaw)). The magnitudes are fidelity.class_move's (short 0.2-0.45 m, long 0.6-1.0 m); x is
    forward (the object lies ahead of Rose: pickup_spot), y to either side. Rose's start is where that
    travel ends with the object at ``standoff`` in her base frame; object and start are redrawn until
    the object is in the Hawk's view, Rose's start, goal and drives (to the object, then towards Dummy
    for the handover) are free and both walls stay in the laser's range."""
    mag = np.abs(class_move(cls, rng))
    yaw = geo.yaw
    for _ in range(tries):
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        travel = (float(mag[0]), float(mag[1]) * side if mag[1] else 0.0)
        ox, oy = float(rng.uniform(0.0, geo.room[0])), float(rng.uniform(0.0, geo.room[1]))
        if not geo.in_view(ox, oy) or any(math.hypot(ox - bx, oy - by) < 0.2 for bx, by in geo.boxes):
            continue
        # the goal: the object at the standoff ahead; the start: the goal minus the travel
        gx, gy = compose((ox, oy, yaw + math.pi), standoff)
        sx, sy = compose((gx, gy, yaw + math.pi), travel)
        handover = (geo.dummy[0], geo.dummy[1] - 0.7)
        if (geo.base_ok(gx, gy) and geo.base_ok(sx, sy) and geo.path_ok((sx, sy), (gx, gy))
                and geo.path_ok((gx, gy), handover)):
            return travel, (sx, sy, yaw), (ox, oy, float(rng.uniform(-math.pi, math.pi)))
    raise RuntimeError("no placement of class %s in %d tries" % (cls, tries))


def place_runs(runs, seed, geo, standoff=STANDOFF, variants=("give",), classes=CLASSES):
    """The runs' specifications, in class blocks like the thesis' table 4: dicts with run (1-based),
    class, variant, travel, start, object (place_run) and lab_seed. The i-th run of a class draws
    from its own generator (seed, class, i), so --runs 6 is the first run of each class of --runs 24."""
    out = []
    n = 0
    for c, (cls, count) in enumerate(zip(classes, class_counts(runs, classes))):
        for i in range(count):
            n += 1
            travel, start, obj = place_run(cls, np.random.default_rng([int(seed), c, i]), geo, standoff)
            out.append({"run": n, "class": cls, "variant": variants[(n - 1) % len(variants)], "travel": travel,
                        "start": start, "object": obj, "lab_seed": int(seed) * 10000 + 100 * c + i})
    return out


def travel_class(dx, dy, short=0.5, still=0.05):
    """The equivalence class of a base-frame travel (m): an axis that moves < ``still`` is not named."""
    parts = []
    for name, d in (("X", dx), ("Y", dy)):
        if abs(d) >= still:
            parts.append("%s-%s" % (name, "short" if abs(d) < short else "long"))
    return "+".join(parts) or "none"


# ---- the SPEC §8 formulas (ROS-free) -----------------------------------------------------------------
def formula_terms(variant, parts):
    """The named durations the variant's formula uses, from a handover's t_parts (s): every linear
    stretch has its own key (``near_X`` the approach, ``near_X_retreat`` the retreat, the formula's
    second near_X); a part the log lacks counts 0."""
    p = {k: float(v) for k, v in (parts or {}).items() if isinstance(v, (int, float))}
    if variant not in FORMULAS:
        raise ValueError("variant must be one of %s, not %r" % (", ".join(VARIANTS), variant))
    names = ("move_A", "move_B", "close_A", "close_B", "open_A", "open_B", "near_A", "near_B",
             "near_A_retreat", "near_B_retreat")
    return {k: p.get(k, 0.0) for k in names}


def formula_t(variant, parts):
    """SPEC §8's handover time of ``variant`` from the measured parts (s)."""
    t = formula_terms(variant, parts)
    back = max(t["move_A"], t["move_B"])
    if variant == "give":
        return t["move_A"] + t["move_B"] + t["near_B"] + t["close_B"] + t["open_A"] + t["near_B_retreat"] + back
    if variant == "take":
        return t["move_A"] + t["move_B"] + t["near_B"] + t["close_A"] + t["open_B"] + t["near_A_retreat"] + back
    return (max(t["move_A"] + t["near_A"], t["move_B"] + t["near_B"]) + t["close_A"] + t["open_B"]
            + t["near_A_retreat"] + back)


def measured_t(parts, t_total=None):
    """The measured handover time without the negotiation (s): the handover log's t minus its
    negotiation part when the log's t is known, else the sum of the parts."""
    p = {k: float(v) for k, v in (parts or {}).items() if isinstance(v, (int, float))}
    if t_total is not None:
        return float(t_total) - p.get("negotiation", 0.0)
    return sum(v for k, v in p.items() if k != "negotiation") if p else None


# ---- one run's row (ROS-free) ------------------------------------------------------------------------
def handover_log(report):
    """The last handover log of a report (task_result.handovers), or {}."""
    res = (report or {}).get("task_result") or {}
    logs = res.get("handovers") if isinstance(res, dict) else None
    return logs[-1] if isinstance(logs, list) and logs and isinstance(logs[-1], dict) else {}


def base_axes(eta, yaw):
    """η (move_base's odom_error: map dx, dy) along Rose's base axes at ``yaw`` (no rotation during
    the drive), the thesis' convention: x > 0 = odometry ahead. (None, None) when missing."""
    if not eta or len(eta) != 2 or any(v is None for v in eta):
        return None, None
    c, s = math.cos(yaw), math.sin(yaw)
    return c * eta[0] + s * eta[1], -s * eta[0] + c * eta[1]


def _cm(v):
    return None if v is None else 100.0 * float(v)


def make_row(spec, report, opts, wall_s=None, startup_s=None, error=None, cpu=None, teardown_s=None):
    """The CSV row of one run from its spec and the tidy-up's report (report["metrics"], the
    interface of rats_lab.scenario.run); ``error``: why the run produced no report."""
    m = dict((report or {}).get("metrics") or {})
    eta_b = base_axes(m.get("eta"), spec["start"][2])
    variant = m.get("variant") or spec["variant"]
    parts = m.get("t_parts") or None
    log = handover_log(report)
    t_ho = measured_t(parts, log.get("t")) if parts else None
    t_f = formula_t(variant, parts) if parts and variant in FORMULAS else None
    result = m.get("result") if m.get("result") in RESULTS else "error"
    msg = m.get("error_message")
    if error:
        msg = error
    elif result == "error" and not msg:
        msg = "the tidy-up report has no metrics" if report else "no report"
    t_s, t_sim = m.get("t_s"), m.get("t_sim_s")
    return {
        "run": spec["run"], "class": spec["class"], "variant": variant, "pipeline": opts.get("pipeline"),
        "noise": opts.get("noise"), "seed": opts.get("seed"), "lab_seed": spec["lab_seed"],
        "travel_x": spec["travel"][0], "travel_y": spec["travel"][1], "object_x": spec["object"][0],
        "object_y": spec["object"][1], "object_yaw": spec["object"][2], "start_x": spec["start"][0],
        "start_y": spec["start"][1], "result": result,
        "error_code": m.get("error_code"), "error_message": msg, "gamma_cm": _cm(m.get("gamma_m")),
        "eta_x_cm": _cm(eta_b[0]), "eta_y_cm": _cm(eta_b[1]), "k_pickup": m.get("k_pickup"), "j": m.get("j"),
        "k": m.get("k"), "iota_cm": _cm(m.get("iota_m")), "t_s": t_s, "t_sim_s": t_sim,
        "rtf": (float(t_sim) / float(t_s)) if t_s and t_sim is not None and float(t_s) > 0 else None,
        "t_handover_s": t_ho, "t_formula_s": t_f, "final_error_cm": _cm(m.get("final_error_m")),
        "wall_s": wall_s, "startup_s": startup_s, "teardown_s": teardown_s, "t_parts": parts,
        "steps": step_times(report) or None, "cpu": cpu or None,
    }


# ---- where the time goes (ROS-free) -------------------------------------------------------------------
def node_name(cmdline):
    """A ROS process's name from its command line (``__name:=x``, else roslaunch / rosmaster / the
    program's base name)."""
    for a in cmdline:
        if a.startswith("__name:="):
            return a.split(":=", 1)[1]
    for a in cmdline:
        b = os.path.basename(a)
        if b in ("roslaunch", "rosmaster", "rosout", "tidy_up"):
            return b
    return os.path.basename(cmdline[0]) if cmdline else "?"


def processes(proc="/proc"):
    """{pid: (ppid, command line, CPU seconds)} of every live process (read from /proc)."""
    tick = float(os.sysconf("SC_CLK_TCK"))
    out = {}
    for pid in os.listdir(proc):
        if not pid.isdigit():
            continue
        try:
            with open(os.path.join(proc, pid, "stat")) as f:
                stat = f.read()
            with open(os.path.join(proc, pid, "cmdline"), "rb") as f:
                cmd = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()   # from field 3 (state) on
        out[int(pid)] = (int(fields[1]), cmd, (int(fields[11]) + int(fields[12])) / tick)
    return out


def descendants(root, procs=None):
    """``root`` and every live process below it (roslaunch puts each node into its own session, so
    its process group misses them)."""
    procs = processes() if procs is None else procs
    keep, todo = set(), [int(root)]
    while todo:
        p = todo.pop()
        if p not in keep:
            keep.add(p)
            todo += [c for c, (pp, _, _) in procs.items() if pp == p]
    return {p for p in keep if p in procs}


def tree_cpu(root, procs=None):
    """{process name: CPU seconds (user + system) so far} of ``root`` and its live descendants."""
    procs = processes() if procs is None else procs
    out = {}
    for p in descendants(root, procs):
        name = node_name(procs[p][1])
        out[name] = out.get(name, 0.0) + procs[p][2]
    return out


def end_tree(root, grace=0.5, marker=None):
    """End ``root`` and all its descendants at once: SIGTERM to every one, SIGKILL to what is left
    after ``grace`` s. A run's lab is discarded after its report is written (the memory file is
    written atomically), and roslaunch's orderly SIGINT shut-down (every node unregistering each
    topic with a loaded master) took a median 9.8 s a run; rospy takes SIGTERM the same slow way
    (3.3 s with a 3 s grace). ``marker``: a text every process of the run has in its command line
    (the run's log directory) - a node whose roslaunch ended first is re-parented to init and no
    longer a descendant (one rosout outlived its run that way). Returns the pids still alive (none
    expected)."""
    import signal
    pids = set()
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 10.0)):
        pids |= descendants(root) | (marked(marker) if marker else set())
        for p in pids:
            try:
                os.kill(p, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            pids = {p for p in pids if os.path.exists("/proc/%d" % p) and not _zombie(p)}
            if not pids:
                return set()
            time.sleep(0.05)
    return pids


def marked(marker):
    """The live pids whose command line contains ``marker`` (from /proc; this process excluded)."""
    found = set()
    for name in os.listdir("/proc"):
        if name.isdigit() and int(name) != os.getpid():
            try:
                with open("/proc/%s/cmdline" % name, "rb") as f:
                    if marker.encode() in f.read():
                        found.add(int(name))
            except OSError:
                pass
    return found


def _zombie(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return False


def step_times(report):
    """{step: wall s} of a tidy-up report's steps (the ones that ran)."""
    return {st["step"]: float(st["t_s"]) for st in (report or {}).get("steps", [])
            if isinstance(st, dict) and isinstance(st.get("t_s"), (int, float)) and st.get("step") not in ("object",)}


def time_table(rows):
    """Markdown lines: the median wall time of start-up, each step and the handover's parts, and the
    CPU seconds per process summed over the runs (what to make faster first)."""
    cols = {}
    for r in rows:
        for k, v in (("start-up (roslaunch until the task starts)", r.get("startup_s")),
                     ("shut-down", r.get("teardown_s"))):
            if v is not None:
                cols.setdefault(k, []).append(v)
        for k, v in (r.get("steps") or {}).items():
            cols.setdefault("step %s" % k, []).append(v)
        for k, v in (r.get("t_parts") or {}).items():
            cols.setdefault("  handover part %s" % k, []).append(v)
    out = ["| phase | runs | median wall s | total wall s |", "|---|---|---|---|"]
    for k, v in cols.items():
        out.append("| %s | %d | %.1f | %.0f |" % (k, len(v), float(np.median(v)), float(np.sum(v))))
    cpu = {}
    for r in rows:
        for k, v in (r.get("cpu") or {}).items():
            cpu[k] = cpu.get(k, 0.0) + v
    if cpu:
        total = sum(cpu.values())
        out += ["", "CPU seconds per process over the runs (%.0f s in all):" % total, "",
                "| process | CPU s | share |", "|---|---|---|"]
        for k, v in sorted(cpu.items(), key=lambda kv: -kv[1]):
            out.append("| %s | %.0f | %.0f %% |" % (k, v, 100.0 * v / total if total else 0.0))
    return out


# ---- outputs (ROS-free) ------------------------------------------------------------------------------
def _csv_value(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "%.6g" % v
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    return str(v)


def write_csv(rows, path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([_csv_value(r.get(c)) for c in CSV_COLUMNS])


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _median(vals):
    v = [abs(float(x)) for x in vals if x is not None]
    return float(np.median(v)) if v else None


def _fmt(v, spec="%.1f"):
    return "-" if v is None else (spec % v if isinstance(v, (int, float)) else str(v))


def summary(rows):
    """Counts and medians the markdown, the plot and the result lines share."""
    n = len(rows)
    counts = {r: sum(1 for x in rows if x["result"] == r) for r in RESULTS + ("error",)}
    iotas = [x["iota_cm"] for x in rows if x["iota_cm"] is not None]
    per_variant = {}
    for v in VARIANTS:
        mine = [x for x in rows if x["variant"] == v and x["t_handover_s"] is not None and x["iota_cm"] is not None]
        if mine:
            per_variant[v] = {"n": len(mine), "t": _median([x["t_handover_s"] for x in mine]),
                              "formula": _median([x["t_formula_s"] for x in mine]),
                              "k": [x["k"] for x in mine if x["k"] is not None]}
    rtfs = [(x["t_sim_s"], x["t_s"]) for x in rows if x["t_s"] and x["t_sim_s"] is not None]
    return {"n": n, "counts": counts, "iota_max_cm": max(iotas) if iotas else None, "iota_n": len(iotas),
            "per_variant": per_variant,
            "rtf": (sum(a for a, _ in rtfs) / sum(b for _, b in rtfs)) if rtfs else None}


def thesis_rows(table):
    return {r["run"]: r for r in (table or {}).get("runs", [])}


def write_md(rows, path, opts, table=None, wall_s=None, load=None):
    """system_test.md: the runs beside the thesis' table 4 (same run number = same class when the
    series has 24 runs), the result counts, per class medians, the handover times vs SPEC §8."""
    s = summary(rows)
    th = thesis_rows(table)
    c = s["counts"]
    out = ["# RATS system test (thesis table 4, SPEC §9)", "",
           "`%s`" % opts.get("command", "bench/system_test.py"), "",
           "seed %s, noise %s, pipeline %s, variant %s; %d runs; wall %s; mean real-time factor %s; load %s"
           % (opts.get("seed"), opts.get("noise"), opts.get("pipeline"), opts.get("variant"), s["n"],
              "-" if wall_s is None else "%.0f s (%.1f min)" % (wall_s, wall_s / 60.0), _fmt(s["rtf"], "%.2f"),
              "-" if not load else "/".join("%.2f" % x for x in load)), "",
           "**%d / %d ok** (thesis: %d / 24); failures: class 1 (pickup) %d, class 2 (negotiation) %d, "
           "class 3 (handover) %d, no report %d (thesis: 3 / 1 / 6). Max ι %s cm over %d handovers (goal < 1 cm)."
           % (c["ok"], s["n"], THESIS_OK, c["fail1"], c["fail2"], c["fail3"], c["error"],
              _fmt(s["iota_max_cm"], "%.2f"), s["iota_n"]), "",
           "Each run: a fresh `roslaunch rats_lab lab.launch` (empty memory file), Rose's start and the object "
           "placed from the seed so that her drive to the object is of the run's class (x forward to the "
           "object, y to either side; short < 0.5 m); η along Rose's base axes (x > 0: odometry ahead); "
           "result ok / fail1 (pickup) / fail2 (negotiation) / fail3 (handover), `error` = no report.", "",
           "## Runs", "",
           "| run | class | variant | travel x, y (m) | γ (cm) | η x, y (cm) | k_pickup | j | k | ι (cm) | t (s) "
           "| final (cm) | result | thesis: γ, η, k, j, ι, result |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t = th.get(r["run"]) if s["n"] == len(th) else None
        ref = "-" if not t else "%.1f, (%.1f, %.1f), %s, %s, %s, %s" % (
            math.hypot(*t["gamma"]), t["eta"][0], t["eta"][1], t["k"], _fmt(t["j"], "%d"), _fmt(t["iota"]),
            t["result"])
        msg = r["error_message"] or ""
        res = r["result"] + ("" if r["result"] == "ok" else " (%s: %s)" % (
            _fmt(r["error_code"], "%d"), msg if len(msg) <= 110 else "..." + msg[-107:]))
        out.append("| %d | %s | %s | %.2f, %.2f | %s | %s, %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["run"], r["class"], r["variant"], r["travel_x"], r["travel_y"], _fmt(r["gamma_cm"]),
            _fmt(r["eta_x_cm"]), _fmt(r["eta_y_cm"]), _fmt(r["k_pickup"], "%d"), _fmt(r["j"], "%d"),
            _fmt(r["k"], "%d"), _fmt(r["iota_cm"], "%.2f"), _fmt(r["t_s"], "%.0f"), _fmt(r["final_error_cm"]),
            res.replace("|", "/"), ref))
    out += ["", "## Per class (median |value|; thesis median in brackets)", "",
            "| class | runs | ok | γ (cm) | η x (cm) | η y (cm) | ι (cm) |", "|---|---|---|---|---|---|---|"]
    for cls in CLASSES:
        mine = [r for r in rows if r["class"] == cls]
        if not mine:
            continue
        ref = [t for t in th.values() if t["class"] == cls]
        tm = lambda f: _median([f(t) for t in ref]) if ref else None  # noqa: E731
        out.append("| %s | %d | %d | %s [%s] | %s [%s] | %s [%s] | %s |" % (
            cls, len(mine), sum(1 for r in mine if r["result"] == "ok"),
            _fmt(_median([r["gamma_cm"] for r in mine])), _fmt(tm(lambda t: math.hypot(*t["gamma"]))),
            _fmt(_median([r["eta_x_cm"] for r in mine])), _fmt(tm(lambda t: t["eta"][0])),
            _fmt(_median([r["eta_y_cm"] for r in mine])), _fmt(tm(lambda t: t["eta"][1])),
            _fmt(_median([r["iota_cm"] for r in mine]), "%.2f")))
    out += ["", "## Handover time per variant vs SPEC §8 (median over the variant's completed handovers, wall s)", "",
            "measured = the handover log's t without its negotiation; formula = SPEC §8's expression of the "
            "variant evaluated on the measured parts (its last term max(move_A, move_B) models the return "
            "to candle).", "",
            "| variant | n | measured t (s) | formula t (s) | measured / formula | k (expected) | formula |",
            "|---|---|---|---|---|---|---|"]
    for v in VARIANTS:
        pv = s["per_variant"].get(v)
        if not pv:
            out.append("| %s | 0 | - | - | - | - (%d) | `%s` |" % (v, K_EXPECTED[v], FORMULAS[v]))
            continue
        ratio = pv["t"] / pv["formula"] if pv["t"] and pv["formula"] else None
        ks = sorted(set(int(k) for k in pv["k"]))
        out.append("| %s | %d | %s | %s | %s | %s (%d) | `%s` |" % (
            v, pv["n"], _fmt(pv["t"]), _fmt(pv["formula"]), _fmt(ratio, "%.2f"),
            "/".join(str(k) for k in ks) or "-", K_EXPECTED[v], FORMULAS[v]))
    pv = s["per_variant"]
    if all(v in pv for v in VARIANTS):
        out += ["", "Expected (SPEC §8): t_rendezvous < t_give = t_take. Measured: rendezvous %.1f s, give %.1f s, "
                "take %.1f s - %s." % (pv["rendezvous"]["t"], pv["give"]["t"], pv["take"]["t"],
                                        "holds" if pv["rendezvous"]["t"] < min(pv["give"]["t"], pv["take"]["t"])
                                        else "does not hold")]
    out += ["", "## Where the time goes", ""] + time_table(rows)
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")
    return s


def plot(rows, path, table=None):
    """system_test.png: γ, η and ι per run beside the thesis' table 4, and the handover times."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    th = thesis_rows(table)
    runs = [r["run"] for r in rows]
    same = len(rows) == len(th)
    fig, ax = plt.subplots(2, 2, figsize=(13, 8))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.07, top=0.91, hspace=0.35, wspace=0.2)
    colors = {"ok": "tab:green", "fail1": "tab:orange", "fail2": "tab:purple", "fail3": "tab:red", "error": "k"}

    def series(a, key, label, thesis=None, scale=1.0):
        a.plot(runs, [np.nan if r[key] is None else abs(r[key]) for r in rows], "o-", label=label + " (RATS)")
        if same and thesis:
            a.plot(runs, [abs(thesis(th[n])) * scale if thesis(th[n]) is not None else np.nan for n in runs],
                   "s--", alpha=0.6, label=label + " (thesis)")
    series(ax[0, 0], "gamma_cm", "γ", lambda t: math.hypot(*t["gamma"]))
    ax[0, 0].set_ylabel("cm")
    ax[0, 0].set_title("Hawk error γ per run")
    series(ax[0, 1], "eta_x_cm", "|η x|", lambda t: t["eta"][0])
    series(ax[0, 1], "eta_y_cm", "|η y|", lambda t: t["eta"][1])
    ax[0, 1].set_ylabel("cm")
    ax[0, 1].set_title("move_base odometry error η of the drive")
    series(ax[1, 0], "iota_cm", "ι", lambda t: t["iota"])
    ax[1, 0].axhline(100 * IOTA_GOAL_M, color="grey", ls=":", label="goal 1 cm")
    top = ax[1, 0].get_ylim()[1]
    for r in rows:
        ax[1, 0].text(r["run"], top * 0.95, r["result"].replace("fail", "F"), color=colors.get(r["result"], "k"),
                      ha="center", fontsize=7)
    ax[1, 0].set_ylabel("cm")
    ax[1, 0].set_title("handover accuracy ι and result per run")
    s = summary(rows)
    names = [v for v in VARIANTS if v in s["per_variant"]]
    x = np.arange(len(names))
    ax[1, 1].bar(x - 0.2, [s["per_variant"][v]["t"] for v in names], 0.4, label="measured")
    ax[1, 1].bar(x + 0.2, [s["per_variant"][v]["formula"] for v in names], 0.4, label="SPEC §8 formula")
    ax[1, 1].set_xticks(x)
    ax[1, 1].set_xticklabels(names)
    ax[1, 1].set_ylabel("s (wall)")
    ax[1, 1].set_title("handover time per variant")
    for a in ax.flat:
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        a.set_xlabel("run")
    fig.suptitle("RATS system test: %d / %d ok (thesis 14 / 24)" % (s["counts"]["ok"], s["n"]))
    fig.savefig(path, dpi=90)
    plt.close(fig)


# ---- the ROS side: one run = one fresh lab ----------------------------------------------------------
def _wait_master(uri, proc, timeout):
    import rosgraph
    master = rosgraph.Master("/system_test", master_uri=uri)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            if master.is_online():
                return True
        except Exception:  # noqa: BLE001 - not up yet
            pass
        time.sleep(0.1)
    return False


def run_one(spec, args, work, log):
    """One run in a fresh lab: -> dict(report or None, wall s (launch start to the driver's end),
    startup s, teardown s, cpu {process: s}, error text or None)."""
    from ros_helpers.processes import free_port, stop_group
    d = os.path.join(work, "run%02d" % spec["run"])
    n = 1
    while os.path.exists(d):      # --repeat: each repetition its own logs
        n += 1
        d = os.path.join(work, "run%02d_%d" % (spec["run"], n))
    os.makedirs(d, exist_ok=True)
    port = free_port()
    # TMPDIR: what the lab's nodes put in temporary files stays in the run's directory (they are
    # ended without their clean-up, end_tree)
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1",
               ROS_HOSTNAME="127.0.0.1", ROS_HOME=os.path.join(d, "ros_home"), TMPDIR=d)
    ox, oy, oyaw = spec["object"]
    rx, ry, ryaw = spec["start"]
    cmd = ["roslaunch", "-p", str(port), "rats_lab", "lab.launch", "seed:=%d" % spec["lab_seed"],
           "noise:=%s" % ("true" if args.noise == "on" else "false"), "real_time_factor:=%g" % args.rtf,
           "object_x:=%.4f" % ox, "object_y:=%.4f" % oy, "object_yaw:=%.4f" % oyaw,
           "rose_x:=%.4f" % rx, "rose_y:=%.4f" % ry, "rose_yaw:=%.6f" % ryaw,
           "pipeline:=%s" % args.pipeline, "memory_file:=%s" % os.path.join(d, "memory.json")]
    report_file = os.path.join(d, "report.json")
    res = {"report": None, "wall": None, "startup": None, "teardown": None, "cpu": None, "error": None}
    t0 = time.monotonic()
    with open(os.path.join(d, "roslaunch.log"), "w") as out:
        lab = subprocess.Popen(cmd, env=env, stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                               start_new_session=True)
        try:
            if not _wait_master(env["ROS_MASTER_URI"], lab, 120.0):
                res["error"] = "no ROS master within 120 s (%s)" % out.name
                return res
            with open(os.path.join(d, "tidy_up.log"), "w") as tl:
                drv = subprocess.Popen(["rosrun", "rats_lab", "tidy_up", "_report_file:=%s" % report_file,
                                        "_timeout:=%g" % args.timeout, "_variant:=%s" % spec["variant"]],
                                       env=env, stdout=tl, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                       start_new_session=True)
                try:
                    drv.wait(timeout=args.timeout + 180.0)   # the driver's own bound + member start-up
                except subprocess.TimeoutExpired:
                    res["error"] = "the tidy-up driver did not end within %.0f s" % (args.timeout + 180.0)
                finally:
                    stop_group(drv)
            res["wall"] = time.monotonic() - t0
            res["cpu"] = tree_cpu(lab.pid)
            if lab.poll() is not None:
                res["error"] = "the lab exited early (code %s, %s)" % (lab.returncode, out.name)
        finally:
            t1 = time.monotonic()
            left = end_tree(lab.pid, marker=os.path.join(d, "ros_home"))
            try:
                lab.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                left.add(lab.pid)
            if left:
                log("[system_test] run %d: processes %s did not end" % (spec["run"], sorted(left)))
            res["teardown"] = time.monotonic() - t1
    try:
        with open(report_file) as f:
            res["report"] = json.load(f)
    except (OSError, ValueError) as e:
        res["error"] = res["error"] or "no report (%s; see %s)" % (e, d)
        return res
    m = res["report"].get("metrics") or {}
    if m.get("t_s") is not None and res["wall"] is not None:
        res["startup"] = res["wall"] - float(m["t_s"])
    return res


def thesis_table():
    from fidelity import thesis_table as load
    return load()


def emit_results(rows, s, args, wall_s, n_total):
    out = Emitter("system_test", runs=s["n"], seed=args.seed, variant=args.variant, noise=args.noise,
                  pipeline=args.pipeline, rtf=args.rtf)
    c = s["counts"]
    out("runs ok", c["ok"], "runs", peer="thesis table 4 (of 24)", peer_value=THESIS_OK,
        ratio=(c["ok"] / s["n"]) / (THESIS_OK / 24.0) if s["n"] else None, ratio_of="ours / thesis success rate",
        goal="%d / %d" % (s["n"], s["n"]) if args.pipeline == "ours" and args.noise == "on" else None,
        met=(c["ok"] == s["n"]) if args.pipeline == "ours" and args.noise == "on" else None)
    for r, n_th in (("fail1", 3), ("fail2", 1), ("fail3", 6), ("error", None)):
        out("failures %s" % r, c[r], "runs", peer="thesis table 4" if n_th is not None else None, peer_value=n_th)
    out("max handover accuracy iota", s["iota_max_cm"], "cm", goal="< 1 cm in every run",
        met=(s["iota_max_cm"] is not None and s["iota_max_cm"] < 100 * IOTA_GOAL_M and s["iota_n"] == s["n"]),
        conditions={"handovers": s["iota_n"]})
    goal_s = WALL_GOAL_S / 24.0 * n_total
    out("wall time", wall_s, "s", peer="issue 10 item 5: 24 runs in 20 min", peer_value=goal_s,
        ratio=wall_s / goal_s, ratio_of="ours / goal", goal="<= %.0f s (%d runs)" % (goal_s, n_total),
        met=wall_s <= goal_s, conditions={"runs_timed": n_total})
    out("mean real-time factor", s["rtf"], "x", conditions={"requested": args.rtf})
    for v, pv in s["per_variant"].items():
        ratio = pv["t"] / pv["formula"] if pv["t"] and pv["formula"] else None
        out("handover time %s" % v, pv["t"], "s", peer="SPEC §8 formula on the measured parts",
            peer_value=pv["formula"], ratio=ratio, ratio_of="measured / formula", conditions={"n": pv["n"]})
        ks = sorted(set(int(k) for k in pv["k"]))
        out("handover k %s" % v, ks[0] if len(ks) == 1 else None, "messages", peer="SPEC §8",
            peer_value=K_EXPECTED[v], goal="= %d" % K_EXPECTED[v], met=ks == [K_EXPECTED[v]] if ks else None,
            conditions={"seen": ks})
    pv = s["per_variant"]
    if all(v in pv for v in VARIANTS):
        out("t_rendezvous / min(t_give, t_take)", pv["rendezvous"]["t"] / min(pv["give"]["t"], pv["take"]["t"]),
            "x", goal="< 1 (SPEC §8)", met=pv["rendezvous"]["t"] < min(pv["give"]["t"], pv["take"]["t"]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=sized(24, 6), help="runs, spread over the 6 classes (thesis: 24)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variant", default="give,take,rendezvous",
                    help="give | take | rendezvous, or a comma list cycled over runs (default: the three cycled, "
                         "so the series measures every variant's handover time)")
    ap.add_argument("--variant-runs", type=int, default=1,
                    help="extra runs (class X-short) per variant the series did not use, for the handover times")
    ap.add_argument("--noise", choices=("on", "off"), default="on")
    ap.add_argument("--pipeline", choices=("ours", "thesis"), default="ours")
    ap.add_argument("--out", default=os.path.join(ROOT, "test_results", "system_test"))
    ap.add_argument("--rtf", type=float, default=0.0, help="lab_sim real_time_factor (0 = as fast as it can)")
    ap.add_argument("--timeout", type=float, default=300.0, help="s (wall) for one tidy-up (the driver's ~timeout)")
    ap.add_argument("--standoff", type=float, nargs=2, default=STANDOFF,
                    help="the object in Rose's base frame at the end of the drive (m)")
    ap.add_argument("--only-runs", default="",
                    help="comma list of run numbers: re-run just these runs of the series (same placement and "
                         "lab seed, e.g. to reproduce a failure); the summary then covers only them")
    ap.add_argument("--repeat", type=int, default=1, help="run each selected run this many times")
    args = ap.parse_args(argv)
    args.repeat = max(1, args.repeat)
    variants = [v.strip() for v in args.variant.split(",") if v.strip()]
    bad = [v for v in variants if v not in VARIANTS]
    if bad or not variants or args.runs < 1:
        ap.error("--variant takes give, take, rendezvous (comma list); --runs >= 1")
    os.makedirs(args.out, exist_ok=True)
    geo = LabGeometry(lab_config())
    specs = place_runs(args.runs, args.seed, geo, standoff=tuple(args.standoff), variants=variants)
    n = len(specs)
    for v in VARIANTS:
        if v not in variants:
            for i in range(args.variant_runs):
                n += 1
                extra = place_runs(1, args.seed * 7919 + n, geo, standoff=tuple(args.standoff), variants=(v,))[0]
                extra.update(run=n, lab_seed=args.seed * 10000 + 9000 + n)
                specs.append(extra)
    if args.only_runs:
        try:
            wanted = [int(x) for x in args.only_runs.split(",") if x.strip()]
        except ValueError:
            ap.error("--only-runs takes run numbers, e.g. 16 or 3,16")
        unknown = sorted(set(wanted) - {sp["run"] for sp in specs})
        if unknown:
            ap.error("--only-runs: no run %s (the series has %d)" % (unknown, len(specs)))
        specs = [sp for sp in specs if sp["run"] in wanted]
        args.runs = len(specs) * args.repeat
    specs = [sp for sp in specs for _ in range(args.repeat)]
    opts = {"seed": args.seed, "noise": args.noise, "pipeline": args.pipeline, "variant": args.variant,
            "command": "bench/system_test.py " + " ".join(sys.argv[1:] if argv is None else argv)}
    work = tempfile.mkdtemp(prefix="system_test_")
    print("[system_test] %d runs (%d in the series + %d for the other variants), logs in %s"
          % (len(specs), args.runs, len(specs) - args.runs, work), flush=True)
    rows = []
    t0 = time.monotonic()
    load0 = os.getloadavg()
    for spec in specs:
        res = run_one(spec, args, work, print)
        wall, startup = res["wall"], res["startup"]
        row = make_row(spec, res["report"], opts, wall_s=wall, startup_s=startup, error=res["error"], cpu=res["cpu"],
                       teardown_s=res["teardown"])
        rows.append(row)
        print("[system_test] run %2d %-16s %-10s travel (%5.2f, %5.2f) m: %-5s gamma %s cm eta (%s, %s) cm "
              "k_pickup %s j %s k %s iota %s cm t %s s, wall %.0f s (start-up %s s)%s" % (
                  spec["run"], spec["class"], row["variant"], row["travel_x"], row["travel_y"], row["result"],
                  _fmt(row["gamma_cm"]), _fmt(row["eta_x_cm"]), _fmt(row["eta_y_cm"]), _fmt(row["k_pickup"], "%s"),
                  _fmt(row["j"], "%s"), _fmt(row["k"], "%s"), _fmt(row["iota_cm"], "%.2f"), _fmt(row["t_s"], "%.0f"),
                  wall or 0.0, _fmt(startup, "%.0f"), "" if row["result"] == "ok" else " - %s %s" % (
                      _fmt(row["error_code"], "%s"), row["error_message"] or "")), flush=True)
    wall_s = time.monotonic() - t0
    series = rows[:args.runs]
    table = thesis_table()
    write_csv(rows, os.path.join(args.out, "system_test.csv"))
    s = write_md(series, os.path.join(args.out, "system_test.md"), opts, table, wall_s, load0)
    # the handover-time table uses every run (the extra variants' runs too)
    full = summary(rows)
    s["per_variant"] = full["per_variant"]
    if len(rows) > len(series):
        with open(os.path.join(args.out, "system_test.md"), "a") as f:
            f.write("\n(The handover times above are from the series; with the %d extra runs for the other "
                    "variants: %s.)\n" % (len(rows) - len(series), ", ".join(
                        "%s %.1f s (n=%d)" % (v, p["t"], p["n"]) for v, p in full["per_variant"].items())))
    try:
        plot(rows, os.path.join(args.out, "system_test.png"), table)
    except Exception as e:  # noqa: BLE001 - a missing matplotlib must not lose the CSV and the table
        print("[system_test] no plot: %s" % e)
    c = s["counts"]
    print("[system_test] %d / %d ok (thesis 14 / 24); fail1 %d, fail2 %d, fail3 %d, no report %d; max iota %s cm"
          % (c["ok"], s["n"], c["fail1"], c["fail2"], c["fail3"], c["error"], _fmt(s["iota_max_cm"], "%.2f")))
    print("[system_test] wall time %.0f s (%.1f min) for %d runs; mean real-time factor %s; load at start %s; "
          "outputs in %s" % (wall_s, wall_s / 60.0, len(rows), _fmt(s["rtf"], "%.2f"),
                             "/".join("%.2f" % x for x in load0), args.out), flush=True)
    emit_results(series, s, args, wall_s, len(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
