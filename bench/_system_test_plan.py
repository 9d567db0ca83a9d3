"""The system test's series (bench/system_test.py): where each run puts Rose and the object, ROS-free.

4 runs per equivalence class of Rose's travel (short < 0.5 m along her base axis, bench/fidelity.py's
class_move), the object placed from the seed so that the drive to it is of the run's class (object =
start pose + travel + the pickup standoff, yaw uniform), every place checked against lab.yaml
(:class:`LabGeometry`); :func:`series_specs` adds the runs for the variants the series missed and
selects --only-runs / --repeat.
"""
import math
import os

import numpy as np

from fidelity import class_move

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

CLASSES = ("X-short", "X-long", "X-short+Y-short", "X-long+Y-short", "X-short+Y-long", "X-long+Y-long")
VARIANTS = ("give", "take", "rendezvous")
# the object in Rose's base frame where the tidy-up's drive brings her: the arm mount ahead of the
# base centre (youbot_lab_description.urdf.ARM_MOUNT_X 0.143 m) + rats_youbot pickup's pickup_spot (0.25, 0) m
STANDOFF = (0.393, 0.0)
# the side of every run's y travel in Rose's base frame: -1 = her right (base -y; map +y with yaw pi:
# away from the north (window) wall, into the room). One side for all runs, as in the thesis: its
# 24 runs start from one defined start pose (7, "Rose befindet sich in einer definierten
# Startposition") and table 4's eta_y has one sign in all 24 (o_y < l_y, 7.3: "die o entlang der
# Y-Achse immer kleiner ... als l"), which lab_sim's y slip (direction-symmetric: true y exceeds
# the command) gives only with every y move to the same side; with map +y it is the side
# bench/fidelity.py's class_move calibrated lab_sim on (away from the start pose's walls), and the
# side on which the thesis' odometry check picks the wall, not the window row (6.5; 7.3 run 9 is
# its one wrong pick, a Y-short run). Drawing the side at random (before) sent half the Y runs
# towards the window wall, where odometry's short y count lies nearer the window row.
Y_SIDE = -1.0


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
    forward (the object lies ahead of Rose: pickup_spot), y to one side, :data:`Y_SIDE`. Rose's start is where that
    travel ends with the object at ``standoff`` in her base frame; object and start are redrawn until
    the object is in the Hawk's view, Rose's start, goal and drives (to the object, then towards Dummy
    for the handover) are free and both walls stay in the laser's range."""
    mag = np.abs(class_move(cls, rng))
    yaw = geo.yaw
    for _ in range(tries):
        rng.uniform()   # was the side's draw: kept, so that the X-only runs keep their placements
        travel = (float(mag[0]), float(mag[1]) * Y_SIDE if mag[1] else 0.0)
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


def series_specs(runs, seed, variants, standoff=STANDOFF, variant_runs=1, only_runs=None, repeat=1, geo=None):
    """(the runs to do in order, how many of them are the series; the rest are the runs for the
    variants the series did not cycle). ``runs`` placed by place_runs with ``variants`` cycled,
    ``variant_runs`` more per variant not in ``variants`` (their own seeds and lab seeds); with
    ``only_runs`` (run numbers; None = all) just those, and the series is all that remain; each
    run ``repeat`` times. ValueError names a run number the series does not have."""
    geo = geo or LabGeometry(lab_config())
    specs = place_runs(runs, seed, geo, standoff=tuple(standoff), variants=variants)
    n = len(specs)
    for v in VARIANTS:
        if v not in variants:
            for i in range(variant_runs):
                n += 1
                extra = place_runs(1, seed * 7919 + n, geo, standoff=tuple(standoff), variants=(v,))[0]
                extra.update(run=n, lab_seed=seed * 10000 + 9000 + n)
                specs.append(extra)
    n_series = runs
    if only_runs is not None:
        unknown = sorted(set(only_runs) - {sp["run"] for sp in specs})
        if unknown:
            raise ValueError("--only-runs: no run %s (the series has %d)" % (unknown, len(specs)))
        specs = [sp for sp in specs if sp["run"] in only_runs]
        n_series = len(specs) * repeat
    return [sp for sp in specs for _ in range(repeat)], n_series
