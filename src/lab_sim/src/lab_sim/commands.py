"""Validation of brics_actuator commands the way youbot_driver_ros_interface does it (SPEC §3, §10),
without ROS: an entry with a wrong unit is dropped with a warning and the others are applied; a
value beyond the joint's limits (or an unknown joint, or a non-finite value) refuses the whole
command with an error. Partial commands (a subset of the joints) are allowed.

Works on anything shaped like brics_actuator/JointPositions (`.positions`) or JointVelocities
(`.velocities`): elements with `.joint_uri`, `.unit`, `.value`.
"""
import math
from collections import namedtuple

ARM_POSITION_UNIT = "rad"
ARM_VELOCITY_UNIT = "s^-1 rad"
GRIPPER_POSITION_UNIT = "m"

Verdict = namedtuple("Verdict", "accepted warnings error")
"""accepted: {joint_name: value} to apply (empty if refused); warnings: [str] (dropped entries);
error: None or the reason the whole command was refused."""


class JointLimits:
    """name -> (lower, upper) for positions; vmax for velocities."""

    def __init__(self, limits, vmax=None):
        self.limits = dict(limits)
        self.vmax = vmax


def _check(entries, unit, check_value, known, kind):
    accepted, warnings = {}, []
    for e in entries:
        name = getattr(e, "joint_uri", "")
        if name not in known:
            return Verdict({}, warnings, "%s command: unknown joint_uri %r (expected one of %s); "
                           "command refused" % (kind, name, ", ".join(sorted(known))))
        if getattr(e, "unit", "") != unit:
            warnings.append("%s command: joint %s has unit %r, expected %r; entry dropped"
                            % (kind, name, getattr(e, "unit", ""), unit))
            continue
        value = float(getattr(e, "value"))
        err = check_value(name, value)
        if err:
            return Verdict({}, warnings, "%s command refused: %s" % (kind, err))
        accepted[name] = value
    return Verdict(accepted, warnings, None)


def check_positions(msg, limits, unit, kind="position"):
    """Validate a JointPositions-like message against limits (JointLimits)."""
    def check_value(name, v):
        lo, hi = limits.limits[name]
        if not math.isfinite(v):
            return "joint %s value %r is not finite" % (name, v)
        if v < lo or v > hi:
            return "joint %s value %.6g %s is outside [%.6g, %.6g]" % (name, v, unit, lo, hi)
        return None
    return _check(getattr(msg, "positions", []), unit, check_value, limits.limits, kind)


def check_velocities(msg, limits, unit=ARM_VELOCITY_UNIT, kind="velocity"):
    """Validate a JointVelocities-like message: |v| <= limits.vmax."""
    def check_value(name, v):
        if not math.isfinite(v):
            return "joint %s velocity %r is not finite" % (name, v)
        if limits.vmax is not None and abs(v) > limits.vmax + 1e-9:
            return "joint %s velocity %.6g %s exceeds %.6g" % (name, v, unit, limits.vmax)
        return None
    return _check(getattr(msg, "velocities", []), unit, check_value, limits.limits, kind)


def check_twist(vx, vy, wz, max_speed, max_yaw_rate):
    """cmd_vel: non-finite values refuse the twist; magnitudes above the base's speed are clipped
    (the real base saturates). Returns (twist or None, message or None)."""
    vals = (vx, vy, wz)
    if not all(math.isfinite(v) for v in vals):
        return None, "cmd_vel refused: non-finite value in %r" % (vals,)
    clip = lambda v, m: max(-m, min(m, v))  # noqa: E731
    out = (clip(vx, max_speed), clip(vy, max_speed), clip(wz, max_yaw_rate))
    msg = None
    if out != vals:
        msg = "cmd_vel %r clipped to %r (max %.2f m/s, %.2f rad/s)" % (vals, out, max_speed, max_yaw_rate)
    return out, msg
