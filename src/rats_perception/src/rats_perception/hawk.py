"""Hawk, the wall camera member (SPEC §5 ``find_obj``, §7): the object's global position.

Pipeline per request: subscribe to the wall camera (only while working), take ``n_clouds`` fresh
clouds, detect and match the object in each (:func:`rats_perception.detect_objects`,
:func:`~rats_perception.match_object`), transform camera → ``map`` (tf2), average, apply the
position-dependent bias correction (a :mod:`rats_perception.hawk_correction` model, ``~correction``,
fitted from the spots ``calibrate_hawk`` measured), and write ``objects/<name>/position`` =
{frame: map, xyz, yaw, stamp, source: hawk}.

The logic (:func:`locate`, :class:`FindObj`) needs no ROS: the member gets
its clouds and transforms from an ``io`` object (:class:`~rats_perception.ros_io.RosCameraIO` in
the node, fakes in tests).
"""
import os

import numpy as np

from ros_helpers import params

from rats import Action, Member, RatsError
from rats_msgs.error_codes import ErrorCode

from rats_perception import hawk_correction as hc
from rats_perception.common import ACTION_SCHEMA, locate_object, mean_yaw_mod_pi, object_data

DEFAULTS = params.declared("rats_perception", "hawk")   # config/hawk.yaml: every ~param, its unit


def default_calibration_file():
    """config/hawk_calibration.yaml in rats_perception's share directory (source, devel or install)."""
    import rospkg
    return os.path.join(rospkg.RosPack().get_path("rats_perception"), "config", "hawk_calibration.yaml")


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
                    raise RatsError(ErrorCode.TIMEOUT, "no cloud on %s within %.1f s of wall time (~cloud_timeout); "
                                    "the camera renders only while find_obj listens, so a slow simulator or "
                                    "a dead camera driver shows here" % (cfg["cloud_topic"], cfg["cloud_timeout"]))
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
        xy = m.correction.correct(raw)
        position = {"frame": cfg["map_frame"], "xyz": [float(xy[0]), float(xy[1]), size[2] / 2.0],
                    "yaw": float(mean_yaw_mod_pi([h["yaw"] for h in found])),
                    "stamp": float(found[-1]["stamp"]), "source": m.id}
        if path is not None:
            ctx.memory.set(path + "/position", position)
        elif isinstance(ctx.params["object"], dict):
            ctx.params["object"]["position"] = position  # written back through the $ref, if any
        return {"position": position, "raw_xy": [float(raw[0]), float(raw[1])], "detections": len(found),
                "clouds": seen, "calibrated": not m.correction.identity, "correction": m.correction.kind}


class Hawk(Member):
    """The wall camera member. ``io``: clouds and transforms (default: ROS, created lazily);
    ``config``: overrides of :data:`DEFAULTS` (the node reads them from private params);
    ``correction``: a :mod:`~rats_perception.hawk_correction` model (default: the calibration
    file's data fitted with ``config["correction"]``)."""

    def __init__(self, io=None, config=None, correction=None, member_id="hawk", load_calibration=True):
        self.config = dict(DEFAULTS, **(config or {}))
        self._io = io
        self.correction = correction if correction is not None else hc.NoCorrection()
        super().__init__(member_id, actions=[FindObj(self)])
        if correction is None and load_calibration:
            self.load_calibration()

    def load_calibration(self, log=None, warn=None):
        """The correction from ``calibration_file`` and ``correction``; a missing or malformed file
        or an unknown model leaves Hawk uncorrected (logged), it never stops the member."""
        kind = (self.config["correction"] or hc.DEFAULT_MODEL) if self.config["use_calibration"] else "none"
        self.correction = hc.NoCorrection()
        if kind == "none":
            return
        path = self.config["calibration_file"] or default_calibration_file()
        try:
            self.correction = hc.Calibration.load(path).model(kind)
            if log:
                log("hawk: correction %s from %s" % (kind, path))
        except (OSError, ValueError) as e:
            (warn or log or (lambda m: None))("hawk: no usable calibration (%s): positions are uncorrected" % e)

    def get_io(self):
        if self._io is None:
            raise RatsError(ErrorCode.HARDWARE, "hawk: no camera connected (io not set)")
        return self._io
