"""Eye, the gripper camera member (SPEC §5 ``find_obj_near``, §7, §10): the object's precise
local position (top-surface centre, in ``rose/arm_link_0``) and yaw.

Precondition (SPEC §10): Rose's arm is in candle, so the camera looks down at the floor from
high enough — checked via tf: the optical axis within ``max_tilt_deg`` of straight down and the
camera at least ``min_height`` above ``rose/base_footprint``; otherwise PRECONDITION.

A receiver feeds a one-slot newest-cloud buffer (:class:`~rats_perception.common.CloudSlot`);
the analysis holds the slot, so the cloud cannot change under it. No bias correction (5 mm).

Fresh frames only: the camera delivers late and seldom (the thesis' mobile PC: > 1 s delay,
< 1 frame/s; lab_sim: 0.5 s latency, 2 Hz), so a cloud that arrives after the request may show
the scene before it — Rose's arm still on its way to candle. The action waits (bounded by
``cloud_timeout``) for a cloud *captured* after the goal started, i.e. whose header stamp is
newer than the request, or than the goal's optional ``not_before`` (s, the requester's clock,
e.g. the end of its last motion), whichever is later.
"""
import copy
import math

import numpy as np

from ros_helpers import params

from rats import Action, Member, RatsError
from rats_msgs.error_codes import ErrorCode

from rats_perception.common import ACTION_SCHEMA, locate_object, object_data

EYE_SCHEMA = copy.deepcopy(ACTION_SCHEMA)
EYE_SCHEMA["properties"]["not_before"] = {"type": "number", "minimum": 0}
FRESH_EPS = 1e-6     # s: "newer than" the start, not equal to it

DEFAULTS = params.declared("rats_perception", "eye")   # config/eye.yaml: every ~param, its unit


def check_view(T_base_cam, min_height, max_tilt_deg):
    """None if the camera looks down at the floor from high enough, else the reason (str)."""
    T = np.asarray(T_base_cam, dtype=float)
    z_axis = T[:3, 2]
    tilt = math.degrees(math.acos(max(-1.0, min(1.0, -z_axis[2]))))
    if tilt > max_tilt_deg:
        return "camera looks %.0f° away from straight down (max %.0f°): move the arm to candle" % (tilt, max_tilt_deg)
    if T[2, 3] < min_height:
        return "camera only %.2f m above the floor (min %.2f m): move the arm to candle" % (T[2, 3], min_height)
    return None


def locate_near(cloud, T_local_cam, color, size, cfg=None):
    """dict(xyz = top-surface centre in the local frame, yaw about its z (mod π), extent,
    num_points) or None."""
    return locate_object(cloud, T_local_cam, color, size, dict(DEFAULTS, **(cfg or {})), "top_center")


class FindObjNear(Action):
    id = "find_obj_near"
    description = "precise local position (top-surface centre in rose/arm_link_0) and yaw of the object (5 mm)"
    schema = EYE_SCHEMA

    def cost(self, ctx):
        return 0.5

    def execute(self, ctx):
        m = self.member
        cfg = m.config
        io = m.get_io()
        after = io.now()                      # the request: no frame captured before it
        if ctx.params.get("not_before") is not None:
            after = max(after, float(ctx.params["not_before"]))
        color, size, path = object_data(ctx)
        T_base_cam = io.lookup(cfg["base_frame"], cfg["camera_frame"], None, float(cfg["tf_timeout"]))
        why = check_view(T_base_cam, float(cfg["min_height"]), float(cfg["max_tilt_deg"]))
        if why:
            raise RatsError(ErrorCode.PRECONDITION, why)
        io.start()
        try:
            with io.hold(after + FRESH_EPS, float(cfg["cloud_timeout"])) as held:
                if held is None:
                    raise RatsError(ErrorCode.TIMEOUT, "no cloud captured after %.3f s (the request) on %s "
                                    "within %.1f s of wall time (~cloud_timeout)"
                                    % (after, cfg["cloud_topic"], cfg["cloud_timeout"]))
                cloud, frame, stamp = held
                if stamp <= after:            # the slot's contract, checked: never an old frame
                    raise RatsError(ErrorCode.HARDWARE, "cloud stamped %.3f s, not after the request %.3f s"
                                    % (stamp, after))
                ctx.feedback(0.3, "cloud received")
                T = io.lookup(cfg["local_frame"], frame, stamp, float(cfg["tf_timeout"]))
                hit = locate_near(cloud, T, color, size, cfg)
        finally:
            io.stop()
        if hit is None:
            raise RatsError(ErrorCode.PRECONDITION, "object (hsv %s..%s, size %s) not in the gripper camera's view"
                            % (color["hsv_min"], color["hsv_max"], size))
        position = {"frame": cfg["local_frame"], "xyz": [float(v) for v in hit["xyz"]], "yaw": float(hit["yaw"]),
                    "stamp": float(stamp), "source": m.id}
        if path is not None:
            ctx.memory.set(path + "/local_position", position)
        ctx.feedback(1.0, "found")
        return {"position": position, "extent": [float(v) for v in hit["extent"]], "num_points": hit["num_points"]}


class Eye(Member):
    def __init__(self, io=None, config=None, member_id="eye"):
        self.config = dict(DEFAULTS, **(config or {}))
        self._io = io
        super().__init__(member_id, actions=[FindObjNear(self)])

    def get_io(self):
        if self._io is None:
            raise RatsError(ErrorCode.HARDWARE, "eye: no camera connected (io not set)")
        return self._io
