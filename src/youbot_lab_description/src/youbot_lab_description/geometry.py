"""THE youBot arm geometry file (``config/youbot_arm.yaml``) as Python data.

``load()`` returns the parsed file after checking that it describes the youBot structure the
closed-form solver assumes (j1, j5 about +-z; j2..j4 about +-y; links along z; rpy offsets that
make q = candle the straight-up pose). ``velocity_limit()`` and ``gripper_travel()`` are the joint
speed limit and the finger travel every package takes from it (the URDF, lab_sim's driver limits,
rats_ik's solver via ``rats_ik.arm_params``, rats_youbot's watchers); ``default()`` is the default
file, read and checked once.
"""
import copy
import math
import os

import yaml

JOINT_NAMES = ["arm_joint_%d" % i for i in range(1, 6)]


def default_path():
    """config/youbot_arm.yaml in this package's share directory (the source package in the devel
    space, share/youbot_lab_description in the install space), found through rospkg
    (ROS_PACKAGE_PATH)."""
    import rospkg
    return os.path.join(rospkg.RosPack().get_path("youbot_lab_description"), "config", "youbot_arm.yaml")


def _vec(value, n, what):
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ValueError("%s must be a list of %d numbers, got %r" % (what, n, value))
    try:
        out = [float(v) for v in value]
    except (TypeError, ValueError):
        raise ValueError("%s must be a list of %d numbers, got %r" % (what, n, value))
    if not all(math.isfinite(v) for v in out):
        raise ValueError("%s must be finite, got %r" % (what, value))
    return out


def load(path=None):
    """Parse and check the geometry file; returns the dict (``joints`` as a list of dicts).

    Raises ValueError naming the offending entry when the file does not describe a youBot arm
    (the closed-form solver would be wrong for it)."""
    path = path or default_path()
    with open(path) as f:
        geo = yaml.safe_load(f)
    if not isinstance(geo, dict) or "joints" not in geo or "tool" not in geo:
        raise ValueError("%s: needs 'joints' and 'tool'" % path)
    joints = geo["joints"]
    if not isinstance(joints, list) or len(joints) != 5:
        raise ValueError("%s: 'joints' must list the 5 arm joints" % path)
    for i, j in enumerate(joints):
        if not isinstance(j, dict):
            raise ValueError("%s: joints[%d] must be a mapping (name, xyz, rpy, axis, lower, upper, candle), got %r"
                             % (path, i, j))
        what = "%s: joints[%d] (%s)" % (path, i, j.get("name"))
        xyz = _vec(j.get("xyz"), 3, what + " xyz")
        rpy = _vec(j.get("rpy"), 3, what + " rpy")
        axis = _vec(j.get("axis"), 3, what + " axis")
        for key in ("lower", "upper", "candle"):
            if not isinstance(j.get(key), (int, float)) or not math.isfinite(j[key]):
                raise ValueError("%s: %s must be a finite number" % (what, key))
        if not j["lower"] < j["upper"]:
            raise ValueError("%s: lower limit must be below upper limit" % what)
        about_z = i in (0, 4)
        k = 2 if about_z else 1
        if any(abs(axis[m]) > 0 for m in range(3) if m != k) or abs(abs(axis[k]) - 1.0) > 1e-12:
            raise ValueError("%s: axis must be [0, 0, +-1] for j1/j5 and [0, +-1, 0] for j2..j4, got %r"
                             % (what, axis))
        sign = axis[k]
        if any(abs(rpy[m]) > 1e-12 for m in range(3) if m != k):
            raise ValueError("%s: rpy may only turn about the joint axis, got %r" % (what, rpy))
        if abs(rpy[k] + sign * j["candle"]) > 1e-9:
            raise ValueError("%s: rpy offset %r must equal -axis_sign * candle = %r so that q = candle "
                             "is the candle pose" % (what, rpy[k], -sign * j["candle"]))
        if i == 0 and (xyz[0] or xyz[1]):
            raise ValueError("%s: j1 must sit on the z axis of the base frame, got xyz %r" % (what, xyz))
        if i == 1 and xyz[1]:
            raise ValueError("%s: j2 offset must lie in the xz plane of arm_link_1, got %r" % (what, xyz))
        if i >= 2 and (xyz[0] or xyz[1]):
            raise ValueError("%s: links 2..4 must lie along z, got xyz %r" % (what, xyz))
    tool = geo["tool"]
    if not isinstance(tool, dict):
        raise ValueError("%s: 'tool' must be a mapping with xyz (and rpy), got %r" % (path, tool))
    txyz = _vec(tool.get("xyz"), 3, "tool xyz")
    trpy = _vec(tool.get("rpy", [0, 0, 0]), 3, "tool rpy")
    if txyz[0] or txyz[1] or any(trpy):
        raise ValueError("%s: the tool point must lie on the j5 axis with no rotation, got xyz %r rpy %r"
                         % (path, txyz, trpy))
    if "candle" in geo and any(abs(a - j["candle"]) > 1e-12 for a, j in zip(geo["candle"], joints)):
        raise ValueError("%s: top-level 'candle' disagrees with the joints' candle values" % path)
    vmax = geo.get("velocity_limit")
    if isinstance(vmax, bool) or not isinstance(vmax, (int, float)) or not math.isfinite(vmax) or vmax <= 0:
        raise ValueError("%s: velocity_limit must be a positive number (rad/s), got %r" % (path, vmax))
    gripper = geo.get("gripper")
    if not isinstance(gripper, dict):
        raise ValueError("%s: 'gripper' must be a mapping with joints and travel, got %r" % (path, gripper))
    lo, hi = _vec(gripper.get("travel"), 2, "%s: gripper travel" % path)
    if not 0.0 <= lo < hi:
        raise ValueError("%s: gripper travel must be [closed, open] m with 0 <= closed < open, got %r"
                         % (path, gripper.get("travel")))
    fingers = gripper.get("joints")
    if not isinstance(fingers, list) or len(fingers) != 2 or not all(isinstance(f, str) for f in fingers):
        raise ValueError("%s: gripper joints must name the 2 finger joints, got %r" % (path, fingers))
    return geo


_DEFAULT = None


def default():
    """The checked default geometry file, read once (a copy: callers may change it)."""
    global _DEFAULT
    if _DEFAULT is None:
        _DEFAULT = load()
    return copy.deepcopy(_DEFAULT)


def velocity_limit(geo=None):
    """rad/s, every joint (``velocity_limit``)."""
    return float((geo or default())["velocity_limit"])


def gripper_travel(geo=None):
    """(closed, open) m per finger (``gripper.travel``)."""
    lo, hi = (geo or default())["gripper"]["travel"]
    return float(lo), float(hi)
