"""brics_actuator command checking as the real youBot driver does it, without ROS (SPEC §3, §10).

Read from upstream: youbot_driver_ros_interface ``YouBotOODLWrapper::arm{Positions,Velocities}
CommandCallback`` / ``gripperPositionsCommandCallback`` and youbot_driver ``YouBotJoint::setData``,
``JointLimitMonitor::checkLimitsPositionControl``, ``YouBotGripperBar::setData``:

* an empty command warns and does nothing (``EMPTY``);
* an entry whose unit is not the expected one is dropped with a warning (``UNIT``); the others
  still apply;
* the entries left form a name → value map in which the first entry of a joint wins (a later
  duplicate is ignored, ``DUPLICATE``) and names the robot has no joint of are ignored
  (``UNKNOWN_JOINT``) - the driver loops over its own joints and looks each one up;
* each joint's value is then checked on its own: an arm position must lie strictly between the
  limits derived from the encoder ticks of ``youbot-manipulator.cfg`` (:func:`tick_limits`), a
  finger position within [0, max travel] (inclusive); a value outside (or not finite) refuses that
  joint's setpoint with a warning (``LIMIT``) while the command's other joints apply;
* velocities have no limit check in the driver (the limit monitor brakes the joint near its
  limits, which the sim does); a non-finite one is refused (``LIMIT``) and one beyond the joint's
  speed saturates at it with a warning (``SATURATED``: the motor cannot go faster).

Works on anything shaped like brics_actuator/JointPositions (``.positions``) or JointVelocities
(``.velocities``): elements with ``.joint_uri``, ``.unit``, ``.value``.
"""
import math
import time
from collections import namedtuple

ARM_POSITION_UNIT = "rad"        # boost::units::to_string(si::radian)
ARM_VELOCITY_UNIT = "s^-1 rad"   # boost::units::to_string(si::radian_per_second)
GRIPPER_POSITION_UNIT = "m"      # boost::units::to_string(si::meter)

# why an entry (or a whole command) was not applied
EMPTY = "empty"
UNIT = "unit"
UNKNOWN_JOINT = "unknown_joint"
DUPLICATE = "duplicate"
LIMIT = "limit"
SATURATED = "saturated"
WARNED = (EMPTY, UNIT, LIMIT, SATURATED)   # the real driver warns; the others it ignores silently

Refusal = namedtuple("Refusal", "joint reason message")
Refusal.__doc__ = """One entry not applied as sent: joint (None for the whole command), reason (EMPTY,
UNIT, UNKNOWN_JOINT, DUPLICATE, LIMIT, SATURATED) and a message for the log."""

Verdict = namedtuple("Verdict", "accepted refusals")
Verdict.__doc__ = """accepted: {joint: value} to apply (possibly empty); refusals: [Refusal]."""


def tick_limits(gear_ratio, encoder_ticks_per_round, limit_ticks, inverse_direction):
    """(lower, upper) joint limits in rad exactly as youbot_driver's JointLimitMonitor computes
    them from youbot-manipulator.cfg: ``ticks / encoder_ticks_per_round * gear_ratio * 2 pi``,
    negated and swapped for an inverse movement direction. ``gear_ratio`` is a number or
    [numerator, denominator]; ``limit_ticks`` is [LowerLimit, UpperLimit] in encoder ticks."""
    if isinstance(gear_ratio, (list, tuple)):
        gear_ratio = float(gear_ratio[0]) / float(gear_ratio[1])
    if not gear_ratio or not encoder_ticks_per_round:
        raise ValueError("gear ratio and encoder ticks per round must be non-zero")
    lo_t, hi_t = (int(t) for t in limit_ticks)

    def rad(ticks):
        return (float(ticks) / encoder_ticks_per_round) * gear_ratio * (2.0 * math.pi)
    if inverse_direction:
        return rad(-hi_t), rad(-lo_t)
    return rad(lo_t), rad(hi_t)


def encoder_angle(q, gear_ratio, encoder_ticks_per_round):
    """The angle (rad) the driver senses for a joint at ``q``: a whole number of encoder ticks
    (YouBotJoint::getData(JointSensedAngle): ticks / encoder_ticks_per_round * gear_ratio * 2 pi)."""
    if isinstance(gear_ratio, (list, tuple)):
        gear_ratio = float(gear_ratio[0]) / float(gear_ratio[1])
    per_tick = gear_ratio * 2.0 * math.pi / float(encoder_ticks_per_round)
    return round(q / per_tick) * per_tick


class JointLimits:
    """name -> (lower, upper) for positions, ``strict`` (the arm: lower < v < upper) or inclusive
    (the gripper bars: lower <= v <= upper); ``vmax`` for velocities (rad/s)."""

    def __init__(self, limits, vmax=None, strict=True):
        self.limits = {n: (float(lo), float(hi)) for n, (lo, hi) in dict(limits).items()}
        self.vmax = vmax
        self.strict = bool(strict)

    def inside(self, name, v):
        lo, hi = self.limits[name]
        return lo < v < hi if self.strict else lo <= v <= hi


def driver_limits(driver_cfg, vmax=None):
    """The arm's strict JointLimits from lab.yaml's ``driver.joints`` (youbot-manipulator.cfg's
    gear ratios, encoder ticks, limit ticks and directions)."""
    joints = driver_cfg["joints"]
    return JointLimits({name: tick_limits(j["gear_ratio"], j["encoder_ticks_per_round"], j["limit_ticks"],
                                          j["inverse_direction"]) for name, j in joints.items()},
                       vmax=vmax, strict=True)


def gripper_limits(driver_cfg, fingers):
    """The fingers' inclusive JointLimits: [bar spacing offset, offset + max travel] (m)."""
    g = driver_cfg["gripper"]
    lo = float(g.get("bar_spacing_offset", 0.0))
    return JointLimits({f: (lo, lo + float(g["max_travel"])) for f in fingers}, strict=False)


def _entries(entries, unit, limits, kind):
    """The driver's name -> value map: wrong units dropped, first entry of a joint wins."""
    values, refusals = {}, []
    for e in entries:
        name, u, value = getattr(e, "joint_uri", ""), getattr(e, "unit", ""), getattr(e, "value", float("nan"))
        if u != unit:
            refusals.append(Refusal(name, UNIT, "%s command: joint %r has unit %r, expected %r; entry dropped"
                                    % (kind, name, u, unit)))
        elif name in values:
            refusals.append(Refusal(name, DUPLICATE, "%s command: joint %r given again (%r); the first value "
                                    "%r stands" % (kind, name, value, values[name])))
        elif name not in limits.limits:
            refusals.append(Refusal(name, UNKNOWN_JOINT, "%s command: no joint %r here (have %s); ignored"
                                    % (kind, name, ", ".join(sorted(limits.limits)))))
        else:
            values[name] = float(value)
    return values, refusals


def _check(entries, unit, limits, kind, judge):
    """What both checks share: no entries -> EMPTY; wrong units, repeats and unknown joints
    (:func:`_entries`); then ``judge(name, value)`` -> (the accepted value or None, a Refusal or
    None) for each joint left."""
    entries = list(entries)
    if not entries:
        return Verdict({}, [Refusal(None, EMPTY, "%s command has no entries; nothing to do" % kind)])
    values, refusals = _entries(entries, unit, limits, kind)
    accepted = {}
    for name, v in values.items():
        value, refusal = judge(name, v)
        if refusal is not None:
            refusals.append(refusal)
        if value is not None:
            accepted[name] = value
    return Verdict(accepted, refusals)


def check_positions(msg, limits, unit, kind="position"):
    """Check a JointPositions-like message against ``limits`` (JointLimits) -> Verdict."""
    def judge(name, v):
        if math.isfinite(v) and limits.inside(name, v):
            return v, None
        lo, hi = limits.limits[name]
        bounds = "(%.9g, %.9g)" % (lo, hi) if limits.strict else "[%.9g, %.9g]" % (lo, hi)
        return None, Refusal(name, LIMIT, "%s command: joint %s setpoint %r %s is out of range %s; "
                             "refused (the command's other joints apply)" % (kind, name, v, unit, bounds))
    return _check(getattr(msg, "positions", []), unit, limits, kind, judge)


def check_velocities(msg, limits, unit=ARM_VELOCITY_UNIT, kind="velocity"):
    """Check a JointVelocities-like message: non-finite refused, |v| > limits.vmax saturated."""
    def judge(name, v):
        if not math.isfinite(v):
            return None, Refusal(name, LIMIT, "%s command: joint %s velocity %r is not finite; refused"
                                 % (kind, name, v))
        if limits.vmax is not None and abs(v) > limits.vmax:
            sat = math.copysign(limits.vmax, v)
            return sat, Refusal(name, SATURATED, "%s command: joint %s velocity %.6g %s saturates at %.6g"
                                % (kind, name, v, unit, sat))
        return v, None
    return _check(getattr(msg, "velocities", []), unit, limits, kind, judge)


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


class Throttle:
    """At most one log line per key and ``period`` (s, ``clock``: monotonic wall time by default),
    so a client re-publishing a bad command at 20 Hz does not flood rosout. ``__call__(key)``
    returns None (stay quiet) or the number of lines swallowed since the last one it allowed."""

    def __init__(self, period=5.0, clock=time.monotonic):
        self.period = float(period)
        self.clock = clock
        self._last = {}
        self._quiet = {}

    def __call__(self, key):
        now = self.clock()
        last = self._last.get(key)
        if last is not None and now - last < self.period:
            self._quiet[key] = self._quiet.get(key, 0) + 1
            return None
        self._last[key] = now
        return self._quiet.pop(key, 0)
