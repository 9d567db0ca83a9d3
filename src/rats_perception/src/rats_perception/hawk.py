"""Hawk, the wall camera member (SPEC §5 ``find_obj``, §7): the object's global position.

Pipeline per request: subscribe to the wall camera (only while working), take ``n_clouds`` fresh
clouds, detect and match the object in each (:func:`rats_perception.detect_objects`,
:func:`~rats_perception.match_object`), transform camera → ``map`` (tf2), average, apply the
position-dependent bias correction (:class:`BiasModel`, fitted by ``calibrate_hawk``), and write
``objects/<name>/position`` = {frame: map, xyz, yaw, stamp, source: hawk}.

The logic (:func:`locate`, :class:`BiasModel`, :class:`FindObj`) needs no ROS: the member gets
its clouds and transforms from an ``io`` object (:class:`~rats_perception.ros_io.RosCameraIO` in
the node, fakes in tests).
"""
import os

import numpy as np
import yaml

from rats import Action, Member, RatsError
from rats_msgs.error_codes import ErrorCode

from rats_perception.common import ACTION_SCHEMA, locate_object, mean_yaw_mod_pi, object_data

DEFAULTS = {
    "cloud_topic": "/hawk/depth_registered/points",
    "map_frame": "map",
    "n_clouds": 3,                 # detections averaged per request ...
    "max_clouds": 8,               # ... from at most this many clouds (far away, noise can hide it in one)
    "cloud_timeout": 10.0,         # s (wall) to wait for each fresh cloud
    "tf_timeout": 2.0,             # s (wall)
    "plane_threshold": 0.005,      # m, floor RANSAC (SPEC §7)
    "cluster_tolerance": 0.02,     # m: points lie ~5 mm apart at 2.5 m, with ~1 cm depth noise
    "min_points": 10,              # the eraser at 3 m: ~35 pixels, half of them lost in the floor band
    "match_tolerance": 0.3,        # relative size tolerance
    "match_abs_tolerance": 0.012,  # m, size slack for depth noise at range
    "calibration_file": "",        # '' = <package>/config/hawk_calibration.yaml
    "use_calibration": True,
}


def default_calibration_file():
    return os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))),
                        "config", "hawk_calibration.yaml")


class BiasModel:
    """Position-dependent bias of Hawk's floor positions: measured − true = b(measured), each
    axis a polynomial in u = x − x0, v = y − y0 with terms [1, u, v, u², uv, v²] (fewer terms
    when there are few calibration points). :meth:`correct` subtracts it."""

    TERMS = 6

    def __init__(self, origin=(2.0, 1.5), dx=(), dy=(), info=None):
        self.origin = [float(origin[0]), float(origin[1])]
        self.dx = [float(c) for c in dx]
        self.dy = [float(c) for c in dy]
        self.info = dict(info or {})

    @staticmethod
    def _features(xy, origin, n_terms):
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        u, v = xy[:, 0] - origin[0], xy[:, 1] - origin[1]
        f = np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], axis=1)
        return f[:, :n_terms]

    @property
    def identity(self):
        return not any(self.dx) and not any(self.dy)

    def bias(self, xy):
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        out = np.zeros_like(xy)
        for k, c in enumerate((self.dx, self.dy)):
            if c:
                out[:, k] = self._features(xy, self.origin, len(c)) @ np.asarray(c)
        return out

    def correct(self, xy):
        """Corrected (x, y) for measured (x, y) (one point or an (N, 2) array)."""
        arr = np.asarray(xy, dtype=float)
        out = np.atleast_2d(arr) - self.bias(arr)
        return out[0] if arr.ndim == 1 else out

    @classmethod
    def fit(cls, measured_xy, true_xy, origin=(2.0, 1.5), n_terms=None):
        m = np.asarray(measured_xy, dtype=float)
        t = np.asarray(true_xy, dtype=float)
        if m.shape != t.shape or m.ndim != 2 or m.shape[1] != 2:
            raise ValueError("measured and true positions must both be (N, 2), got %s and %s" % (m.shape, t.shape))
        n = len(m)
        if n < 1:
            raise ValueError("calibration needs at least one placement")
        if n_terms is None:
            n_terms = 6 if n >= 10 else (3 if n >= 4 else 1)
        if not 1 <= n_terms <= cls.TERMS or n < n_terms:
            raise ValueError("%d terms need at least as many placements (have %d)" % (n_terms, n))
        f = cls._features(m, origin, n_terms)
        err = m - t
        cx = np.linalg.lstsq(f, err[:, 0], rcond=None)[0]
        cy = np.linalg.lstsq(f, err[:, 1], rcond=None)[0]
        model = cls(origin, cx.tolist(), cy.tolist())
        resid = model.correct(m) - t
        model.info = {"placements": int(n), "terms": int(n_terms),
                      "rms_before_m": float(np.sqrt(np.mean(np.sum(err ** 2, axis=1)))),
                      "rms_after_m": float(np.sqrt(np.mean(np.sum(resid ** 2, axis=1)))),
                      "max_after_m": float(np.max(np.linalg.norm(resid, axis=1)))}
        return model

    def to_dict(self):
        return {"model": "quadratic_xy", "origin": self.origin, "dx": self.dx, "dy": self.dy, "info": self.info}

    @classmethod
    def from_dict(cls, d):
        if not isinstance(d, dict) or d.get("model", "quadratic_xy") != "quadratic_xy":
            raise ValueError("not a hawk calibration (model quadratic_xy): %r" % (d,))
        for k in ("dx", "dy"):
            if not isinstance(d.get(k, []), (list, tuple)) or len(d.get(k, [])) > cls.TERMS:
                raise ValueError("%s must be a list of at most %d coefficients, got %r" % (k, cls.TERMS, d.get(k)))
        try:
            return cls(d.get("origin", (2.0, 1.5)), d.get("dx", []), d.get("dy", []), d.get("info"))
        except (TypeError, ValueError, IndexError) as e:
            raise ValueError("hawk calibration: origin must be [x0, y0] and dx/dy numbers (%s)" % e)

    def save(self, path):
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("# Hawk bias correction, written by calibrate_hawk: measured - true = b(measured),\n"
                    "# b per axis = coefficients of [1, u, v, u^2, u*v, v^2], u = x - origin[0], v = y - origin[1] (m).\n")
            yaml.safe_dump(self.to_dict(), f, default_flow_style=None, sort_keys=False)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path):
        with open(path) as f:
            return cls.from_dict(yaml.safe_load(f))


def locate(cloud, T_map_cam, color, size, cfg=None):
    """The object in one cloud: dict(xyz (map, box centre), yaw (map, mod π), extent, num_points)
    or None.

    ``cloud``: anything :func:`rats_perception.detect_objects` takes (in the camera frame);
    ``T_map_cam``: 4x4 camera → map.
    """
    return locate_object(cloud, T_map_cam, color, size, dict(DEFAULTS, **(cfg or {})), "center")


class FindObj(Action):
    id = "find_obj"
    description = "find the object on the floor with the wall camera; writes its global position (5 cm)"
    schema = ACTION_SCHEMA

    def cost(self, ctx):
        return 0.5 + 0.25 * float(self.member.config["n_clouds"])

    def execute(self, ctx):
        m = self.member
        cfg = m.config
        color, size, path = object_data(ctx)
        io = m.get_io()
        found, seen = [], 0
        io.start()
        try:
            after = io.now()
            n = max(1, int(cfg["n_clouds"]))
            n_max = max(n, int(cfg["max_clouds"]))
            for i in range(n_max):
                if len(found) >= n:
                    break
                if ctx.cancel_requested():
                    raise RatsError(ErrorCode.ABORTED_BY_CORE, "find_obj cancelled")
                cloud, frame, stamp = io.next_cloud(after, float(cfg["cloud_timeout"]))
                if cloud is None:
                    if seen:
                        break  # the camera stopped; judge what was seen
                    raise RatsError(ErrorCode.TIMEOUT, "no cloud on %s within %.0f s" % (cfg["cloud_topic"], cfg["cloud_timeout"]))
                after = stamp + 1e-6
                seen += 1
                T = io.lookup(cfg["map_frame"], frame, stamp, float(cfg["tf_timeout"]))
                hit = locate(cloud, T, color, size, cfg)
                if hit is not None:
                    hit["stamp"] = stamp
                    found.append(hit)
                ctx.feedback(len(found) / float(n), "cloud %d: %s" % (i + 1, "found" if hit else "not found"))
        finally:
            io.stop()
        if not found:
            raise RatsError(ErrorCode.PRECONDITION, "object (hsv %s..%s, size %s) not found in %d wall camera cloud(s)"
                            % (color["hsv_min"], color["hsv_max"], size, seen))
        raw = np.mean([h["xyz"][:2] for h in found], axis=0)
        xy = m.bias_model.correct(raw) if cfg["use_calibration"] else raw
        position = {"frame": cfg["map_frame"], "xyz": [float(xy[0]), float(xy[1]), size[2] / 2.0],
                    "yaw": float(mean_yaw_mod_pi([h["yaw"] for h in found])),
                    "stamp": float(found[-1]["stamp"]), "source": m.id}
        if path is not None:
            ctx.memory.set(path + "/position", position)
        elif isinstance(ctx.params["object"], dict):
            ctx.params["object"]["position"] = position  # written back through the $ref, if any
        return {"position": position, "raw_xy": [float(raw[0]), float(raw[1])], "detections": len(found),
                "clouds": seen, "calibrated": bool(cfg["use_calibration"] and not m.bias_model.identity)}


class Hawk(Member):
    """The wall camera member. ``io``: clouds and transforms (default: ROS, created lazily);
    ``config``: overrides of :data:`DEFAULTS` (the node reads them from private params)."""

    def __init__(self, io=None, config=None, bias_model=None, member_id="hawk", ros=False):
        self.config = dict(DEFAULTS, **(config or {}))
        self._io = io
        self._ros = ros  # node: read ~params and the calibration in on_start (after init_node)
        self.bias_model = bias_model if bias_model is not None else BiasModel()
        super().__init__(member_id, actions=[FindObj(self)])
        if bias_model is None and not ros:
            self.load_calibration()

    def load_calibration(self, log=None):
        path = self.config["calibration_file"] or default_calibration_file()
        if not self.config["use_calibration"]:
            return
        try:
            self.bias_model = BiasModel.load(path)
            if log:
                log("hawk: calibration %s (%s)" % (path, self.bias_model.info))
        except (OSError, ValueError, yaml.YAMLError) as e:
            self.bias_model = BiasModel()
            if log:
                log("hawk: no usable calibration (%s): positions are uncorrected" % e)

    def on_start(self):
        """Node start (after init_node): ~params, the calibration, and the camera io, so tf is
        listening before the first goal."""
        if self._ros:
            self.config.update(load_params())
            self.load_calibration(self.log.info)
            self.get_io()

    def get_io(self):
        if self._io is None:
            from rats_perception.ros_io import RosCameraIO
            self._io = RosCameraIO(self.config["cloud_topic"])
        return self._io


def load_params(prefix="~"):
    """DEFAULTS overridden by the node's private params."""
    from rats_perception.ros_io import load_params as load
    return load(DEFAULTS, prefix)
