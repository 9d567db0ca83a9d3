"""Where Rose drives to pick an object up (SPEC §1 step 3), without ROS.

Rose does not rotate (SPEC §10), so her arm base moves with the base by the same map
displacement. For an object estimated at ``o`` (map xy, e.g. Hawk's rough position) and a spot
``s`` in the arm frame (``pickup_spot``: where the arm grasps best and the Eye sees it), the base
must move by ``Δ = o − (arm_xy + R_arm · s)``, i.e. to ``base_xy + Δ``. When that pose or the
straight drive to it is blocked (walls, the table, and the object itself: the footprint must
not sweep over it), other spots within the arm's reach are tried (nearest to ``s`` first), each
with a straight drive, an L-shaped one (one base axis, then the other) or one around the object.

    plan = plan_drive(lab_map, base_pose, arm_pose_map, object_xy, object_size, spot, cfg)
    plan.target, plan.legs, plan.spot        # base target, the drive's waypoints (map), the spot used

``DriveToObject`` (Rose's ``drive_to_object`` action) plans with the estimate (``loc``), the arm's
tf and the memory position and runs ``move_base`` per leg.
"""
import copy
import math
from collections import namedtuple

import numpy as np

from ros_helpers import params

from rats_youbot.base_map import rectangle

# config/rose.yaml: Rose's ~drive_<key>, units
DRIVE_DEFAULTS = {k[len("drive_"):]: v for k, v in params.declared("rats_youbot", "rose").items() if k.startswith("drive_")}

DETOURS = (0.35, -0.35, 0.5, -0.5)     # m aside (along a base axis) for a drive around the object

DrivePlan = namedtuple("DrivePlan", "target legs spot object_xy")


class DriveError(Exception):
    """No spot from which the arm reaches the object can be driven to; ``message`` says why."""

    def __init__(self, message):
        super().__init__(message)
        self.message = message


def base_target(base_xy, arm_pose_map, object_xy, spot):
    """The base position (map xy) that puts ``object_xy`` at ``spot`` (arm frame xy) without
    rotating; ``arm_pose_map``: the arm base (arm_link_0) in map, 4x4, at ``base_xy``."""
    T = np.asarray(arm_pose_map, float)
    at_spot = T[:2, 3] + T[:2, :2] @ np.asarray(spot, float)[:2]
    return np.asarray(base_xy, float)[:2] + (np.asarray(object_xy, float)[:2] - at_spot)


def spots(spot, cfg=None):
    """Candidate arm-frame spots: the given one first, then others at nearby radii and bearings."""
    c = dict(DRIVE_DEFAULTS, **(cfg or {}))
    s = np.asarray(spot, float)[:2]
    r0, a0 = float(np.hypot(*s)), math.atan2(s[1], s[0])
    out = []
    for da in c["spot_angles_deg"]:
        for dr in c["spot_radii"]:
            r, a = r0 + dr, a0 + math.radians(da)
            if r > 0:
                out.append((r * math.cos(a), r * math.sin(a)))
    return out


def _with_object(lab_map, object_xy, object_size, margin):
    """A copy of the map with the object's box (inflated, any yaw) as an obstacle."""
    m = copy.copy(lab_map)
    side = float(max(object_size[:2])) + 2 * margin if object_size else 2 * margin
    m.obstacles = list(lab_map.obstacles) + [("object", rectangle(object_xy[0], object_xy[1], 0.0, side, side))]
    return m


def legs_for(lab_map, start, target, yaw, margin, step):
    """Waypoints (list of xy) of a clear drive start → target: straight, else along one base axis
    then the other, else around (aside by DETOURS along a base axis, along, back); None when none
    is clear."""
    s, t = np.asarray(start, float)[:2], np.asarray(target, float)[:2]
    if lab_map.check_pose(t[0], t[1], yaw, None, margin) is not None:
        return None
    c, si = math.cos(yaw), math.sin(yaw)
    ex, ey = np.array([c, si]), np.array([-si, c])          # base x and y axes in map
    d = t - s
    options = [[t]]
    for first in (ex, ey):
        corner = s + first * float(first @ d)
        options.append([corner, t])
    for side in (ey, ex):        # around: aside, along, back (the object right behind or ahead)
        for off in DETOURS:
            options.append([s + side * off, t + side * off, t])
    for legs in options:
        p, ok = s, True
        for q in legs:
            if lab_map.check_pose(q[0], q[1], yaw, None, margin) is not None or \
                    lab_map.check_path(p, q, yaw, None, margin, step) is not None:
                ok = False
                break
            p = q
        if ok:
            return [(float(q[0]), float(q[1])) for q in legs if np.linalg.norm(q - s) > 1e-6] or [(float(t[0]), float(t[1]))]
    return None


def plan_drive(lab_map, base_pose, arm_pose_map, object_xy, object_size, spot, cfg=None, margin=0.03, step=0.02):
    """DrivePlan for Rose at ``base_pose`` (x, y, yaw) with her arm base at ``arm_pose_map``
    (4x4 in map) to bring the object at ``object_xy`` to ``spot`` (or the nearest clear
    alternative); DriveError when there is none."""
    c = dict(DRIVE_DEFAULTS, **(cfg or {}))
    o = [float(v) for v in object_xy[:2]]
    if not all(math.isfinite(v) for v in o + [float(v) for v in base_pose[:3]]):
        raise DriveError("object (%s) or base pose (%s) not finite" % (object_xy, base_pose))
    m = _with_object(lab_map, o, object_size, c["object_margin"])
    yaw = float(base_pose[2])
    for sp in spots(spot, c):
        t = base_target(base_pose[:2], arm_pose_map, o, sp)
        legs = legs_for(m, base_pose[:2], t, yaw, margin, step)
        if legs is not None:
            return DrivePlan((float(t[0]), float(t[1])), legs, (round(sp[0], 4), round(sp[1], 4)), tuple(o))
    raise DriveError("no spot within the arm's reach of the object at (%.3f, %.3f) can be driven to from (%.3f, %.3f) "
                     "without rotating (walls, obstacles or the object itself in the way)" % (o[0], o[1], base_pose[0],
                                                                                           base_pose[1]))
