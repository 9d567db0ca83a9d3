"""Shared by the Hawk and Eye members (ROS-free): object data from params/memory, poses, the
one-slot cloud buffer, and rigid transforms as 4x4 numpy matrices."""
import math
import threading
import time

import numpy as np

from rats import RatsError
from rats_msgs.error_codes import ErrorCode

import rats_perception as rp

OBJECT_SCHEMA = {
    "oneOf": [
        {"type": "string", "pattern": "^[a-z0-9_]+(/[a-z0-9_]+)*$"},
        {"type": "object", "required": ["color", "size"],
         "properties": {
             "color": {"type": "object", "required": ["hsv_min", "hsv_max"],
                       "properties": {"hsv_min": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3},
                                      "hsv_max": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}}},
             "size": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0}, "minItems": 3, "maxItems": 3}}},
    ]
}

# params of find_obj / find_obj_near: the object as a memory path ("objects/eraser" or "eraser"),
# or as its data (what {"$ref": "objects/eraser"} resolves to); "name" says where to write.
ACTION_SCHEMA = {
    "type": "object",
    "required": ["object"],
    "properties": {"object": OBJECT_SCHEMA, "name": {"type": "string", "pattern": "^[a-z0-9_]+$"}},
}


def object_data(ctx):
    """(color dict, size [l, w, h], memory path of the object or None) from an action's params."""
    obj = ctx.params["object"]
    path = None
    if isinstance(obj, str):
        path = obj if "/" in obj else "objects/" + obj
        color, size = ctx.memory.get(path + "/color"), ctx.memory.get(path + "/size")
    else:
        color, size = obj.get("color"), obj.get("size")
    if "name" in ctx.params:
        path = "objects/" + ctx.params["name"]
    try:
        hsv_min = [float(v) for v in color["hsv_min"]]
        hsv_max = [float(v) for v in color["hsv_max"]]
        size = [float(v) for v in size]
    except (TypeError, KeyError, ValueError):
        raise RatsError(ErrorCode.SCHEMA, "object needs color {hsv_min, hsv_max} and size [l, w, h], got %r, %r"
                        % (color, size))
    if len(hsv_min) != 3 or len(hsv_max) != 3 or len(size) != 3 or min(size) <= 0:
        raise RatsError(ErrorCode.SCHEMA, "object color must be 3 numbers each and size 3 positive lengths")
    if not (0 <= hsv_min[0] <= 360 and 0 <= hsv_max[0] <= 360 and all(0 <= v <= 1 for v in hsv_min[1:] + hsv_max[1:])):
        raise RatsError(ErrorCode.SCHEMA, "hsv: h in [0, 360] degrees, s and v in [0, 1]; got %r .. %r" % (hsv_min, hsv_max))
    return {"hsv_min": hsv_min, "hsv_max": hsv_max}, size, path


def locate_object(cloud, T_target_cam, color, size, cfg, point="center"):
    """The object in one cloud (SPEC §7 steps 2-6), the one pipeline of Hawk and Eye.

    Detects with ``cfg``'s ``plane_threshold``, ``cluster_tolerance``, ``min_points``, matches by
    size with ``match_tolerance``/``match_abs_tolerance`` (clusters too large to match are not
    described, :func:`rats_perception.match_footprint_limit`), and maps the detection's ``point``
    (``"center"`` or ``"top_center"``) and yaw through ``T_target_cam`` (4x4 camera -> target).
    Returns dict(xyz, yaw (mod π), extent, num_points, candidates (clusters described)) or None.
    """
    limit = rp.match_footprint_limit(size, cfg["match_tolerance"], cfg["match_abs_tolerance"])
    dets = rp.detect_objects(cloud, color["hsv_min"], color["hsv_max"], cfg["plane_threshold"],
                             cfg["cluster_tolerance"], int(cfg["min_points"]), max_footprint=limit)
    best = rp.match_object(dets, size, cfg["match_tolerance"], cfg["match_abs_tolerance"])
    if best is None:
        return None
    T = np.asarray(T_target_cam, dtype=float)
    xyz = T[:3, :3] @ best[point] + T[:3, 3]
    return {"xyz": xyz, "yaw": rp.yaw_of(best["rotation"], T[:3, :3]), "extent": best["extent"],
            "num_points": int(best["num_points"]), "candidates": len(dets)}


yaw_mod_pi = rp.yaw_mod_pi  # (-π/2, π/2]; here too for the members' callers


def mean_yaw_mod_pi(yaws):
    """Circular mean of yaws defined modulo π."""
    s = sum(math.sin(2 * y) for y in yaws)
    c = sum(math.cos(2 * y) for y in yaws)
    return yaw_mod_pi(0.5 * math.atan2(s, c))


class CloudSlot:
    """The newest cloud, one slot, guarded by a lock (SPEC §7: a cloud cannot be overwritten
    during analysis).

    The receiver thread calls :meth:`put`. An analysis holds the slot with ``with
    slot.hold(after, timeout) as msg:``; while it is held, :meth:`put` parks the newest arrival
    (one slot too) and the held cloud stays untouched; on release the parked one moves in.
    ``stamp_of(msg)`` gives a message's time (seconds) for the freshness test.
    """

    def __init__(self, stamp_of=lambda m: m.header.stamp.to_sec()):
        self._stamp_of = stamp_of
        self._cond = threading.Condition()
        self._msg = None
        self._parked = None
        self._held = False
        self.received = 0

    def put(self, msg):
        with self._cond:
            self.received += 1
            if self._held:
                self._parked = msg
            else:
                self._msg = msg
            self._cond.notify_all()

    def clear(self):
        with self._cond:
            self._msg = self._parked = None

    def hold(self, after=None, timeout=5.0):
        return _Held(self, after, timeout)

    def _acquire(self, after, timeout):
        deadline = time.monotonic() + timeout
        with self._cond:
            while True:
                if self._held:
                    pass  # another analysis holds it: wait for its release
                elif self._msg is not None and (after is None or self._stamp_of(self._msg) >= after):
                    self._held = True
                    return self._msg
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(min(left, 0.1))

    def _release(self):
        with self._cond:
            self._held = False
            if self._parked is not None:
                self._msg, self._parked = self._parked, None
            self._cond.notify_all()


class _Held:
    def __init__(self, slot, after, timeout):
        self.slot, self.after, self.timeout, self.msg = slot, after, timeout, None

    def __enter__(self):
        self.msg = self.slot._acquire(self.after, self.timeout)
        return self.msg

    def __exit__(self, *exc):
        if self.msg is not None:
            self.slot._release()
        return False
