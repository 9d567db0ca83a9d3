"""Rose's map of the lab (no ROS): the walls the laser sees (window recesses included) and the
places her footprint may go.

The map is RATS-side configuration (``config/lab_map.yaml``, or a dict given as ~params), never
lab_sim's internals::

    m = LabMap.load(path)               # or LabMap.from_dict({...})
    m.pieces                            # WallPiece: straight wall faces the laser can measure
    m.check_pose(x, y, yaw, footprint, margin)          # None or a reason (str)
    m.check_path((x0, y0), (x1, y1), yaw, footprint, margin, step)

Frame ``map`` (SPEC §2): origin in the corner of the north wall (y = 0) and the east wall
(x = 0), +x along the north wall, +y into the room. The north wall's window recesses are
pieces of their own, ``depth`` behind the wall's face.
"""
import math
from collections import namedtuple

import numpy as np

WallPiece = namedtuple("WallPiece", "name a b normal offset")
WallPiece.__doc__ = """A straight wall face from ``a`` to ``b`` (map, m); ``normal``: unit vector
pointing out of the room (from the robot towards the wall); the face is {p : normal·p = offset}."""


def _piece(name, a, b, normal):
    n = np.asarray(normal, float)
    return WallPiece(name, np.asarray(a, float), np.asarray(b, float), n, float(n @ np.asarray(a, float)))


def rectangle(cx, cy, yaw, length, width):
    """(4, 2) corners of a rectangle centred on (cx, cy), ``length`` along the heading ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    hl, hw = 0.5 * length, 0.5 * width
    local = np.array([[hl, hw], [-hl, hw], [-hl, -hw], [hl, -hw]])
    return local @ np.array([[c, s], [-s, c]]) + [cx, cy]


def _overlap(poly_a, poly_b):
    """Separating-axis test of two convex polygons ((N, 2) corners in order)."""
    for poly in (poly_a, poly_b):
        for i in range(len(poly)):
            e = poly[(i + 1) % len(poly)] - poly[i]
            axis = np.array([-e[1], e[0]])
            pa, pb = poly_a @ axis, poly_b @ axis
            if pa.max() <= pb.min() or pb.max() <= pa.min():
                return False
    return True


class LabMap:
    """Room ``size`` (x, y), north-wall ``recesses`` [{x: [x0, x1], depth}], rectangular
    ``obstacles`` [{name, center, size}], Rose's ``start`` pose and ``footprint``."""

    def __init__(self, size, recesses=(), obstacles=(), start=(0.0, 0.0, 0.0), footprint=(0.60, 0.396),
                 frame="map"):
        self.size = (float(size[0]), float(size[1]))
        if not all(math.isfinite(v) and v > 0 for v in self.size):
            raise ValueError("map: room size must be two positive lengths, got %r" % (size,))
        self.recesses = []
        for r in recesses:
            x0, x1 = float(r["x"][0]), float(r["x"][1])
            depth = float(r["depth"])
            if not (0.0 <= x0 < x1 <= self.size[0]) or depth <= 0:
                raise ValueError("map: recess %r must lie in the north wall with a positive depth" % (r,))
            self.recesses.append((x0, x1, depth))
        self.recesses.sort()
        self.obstacles = []
        for o in obstacles:
            c, s = [float(v) for v in o["center"]], [float(v) for v in o["size"]]
            self.obstacles.append((str(o.get("name", "obstacle")), rectangle(c[0], c[1], 0.0, s[0], s[1])))
        self.start = tuple(float(v) for v in start)
        if len(self.start) != 3:
            raise ValueError("map: rose start must be [x, y, yaw], got %r" % (start,))
        self.footprint = (float(footprint[0]), float(footprint[1]))
        self.frame = str(frame)
        self.pieces = self._pieces()

    @classmethod
    def from_dict(cls, d):
        room = d.get("room", {})
        rose = d.get("rose", {})
        return cls(room.get("size", (5.0, 4.0)), room.get("recesses", ()), d.get("obstacles", ()),
                   rose.get("start", (0.0, 0.0, 0.0)), rose.get("footprint", (0.60, 0.396)), d.get("frame", "map"))

    @classmethod
    def load(cls, path):
        import yaml
        with open(path) as f:
            return cls.from_dict(yaml.safe_load(f) or {})

    def _pieces(self):
        W, H = self.size
        out, x, k = [], 0.0, 0
        for r, (x0, x1, depth) in enumerate(self.recesses):
            if x0 > x:
                out.append(_piece("north_%d" % k, (x, 0.0), (x0, 0.0), (0.0, -1.0)))
                k += 1
            out.append(_piece("recess_%d" % r, (x0, -depth), (x1, -depth), (0.0, -1.0)))
            x = x1
        if x < W:
            out.append(_piece("north_%d" % k, (x, 0.0), (W, 0.0), (0.0, -1.0)))
        out.append(_piece("east", (0.0, 0.0), (0.0, H), (-1.0, 0.0)))
        out.append(_piece("south", (0.0, H), (W, H), (0.0, 1.0)))
        out.append(_piece("west", (W, 0.0), (W, H), (1.0, 0.0)))
        return out

    # -- where Rose may go ---------------------------------------------------------------------
    def check_pose(self, x, y, yaw, footprint=None, margin=0.0):
        """None if Rose's footprint (inflated by ``margin``) at (x, y, yaw) is inside the room and
        clear of every obstacle; else the reason."""
        vals = (x, y, yaw)
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals):
            return "the pose (%s) is not finite" % ", ".join(str(v) for v in vals)
        L, Wd = footprint or self.footprint
        poly = rectangle(x, y, yaw, L + 2 * margin, Wd + 2 * margin)
        W, H = self.size
        if poly[:, 0].min() < 0 or poly[:, 1].min() < 0 or poly[:, 0].max() > W or poly[:, 1].max() > H:
            return ("(%.3f, %.3f) is outside the room (%.2f x %.2f m) minus Rose's footprint (%.3f x %.3f m + %.3f m)"
                    % (x, y, W, H, L, Wd, margin))
        for name, rect in self.obstacles:
            if _overlap(poly, rect):
                return "Rose's footprint at (%.3f, %.3f) would overlap the %s" % (x, y, name)
        return None

    def check_path(self, start, goal, yaw, footprint=None, margin=0.0, step=0.02):
        """None if the footprint stays clear along the straight line start → goal (samples every
        ``step`` m, both ends included); else the first reason."""
        s, g = np.asarray(start, float), np.asarray(goal, float)
        n = max(1, int(math.ceil(np.linalg.norm(g - s) / max(step, 1e-3))))
        for i in range(n + 1):
            p = s + (g - s) * (i / n)
            why = self.check_pose(float(p[0]), float(p[1]), yaw, footprint, margin)
            if why is not None:
                if i == 0:
                    continue    # the start may touch the margin already; only moving into trouble counts
                return why if i == n else "the straight path to (%.3f, %.3f) is blocked: %s" % (g[0], g[1], why)
        return None
