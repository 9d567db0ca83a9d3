"""The youBot driver's joint trajectory execution without ROS: what youbot_driver_ros_interface's
``arm_1/arm_controller/follow_joint_trajectory`` does with a control_msgs/FollowJointTrajectory
goal (``YouBotOODLWrapper::armJointTrajectoryGoalCallback`` / ``...CancelCallback`` and the
success check in ``publishOODLSensorReadings``) and how youbot_driver's per-joint
``JointTrajectoryController`` and ``PidController`` turn it into joint velocities.

As upstream, including its quirks (lab_sim stands in for the hardware, so a client sees what
it would see on a youBot):

* a goal is rejected unless it names exactly the arm's five joints and every point carries five
  positions, velocities and accelerations (:func:`check_goal`); the name order is NOT used:
  positions[j] goes to arm_joint_(j+1);
* an accepted goal replaces the active one without ending it (upstream leaves the old goal
  without a result); the new points are appended to the segments still running, timed from now;
* segment i runs from point i-1 (for i = 0: the end of what was there before) to point i, starts
  at start + time_from_start[i] and lasts time_from_start[i] - time_from_start[i-1] (upstream's
  timing: one segment later than the points' own times); each is a quintic in position, velocity
  and acceleration. Before the first trajectory "what was there before" is a dummy at angle 0, so
  a first trajectory whose first point is not at t = 0 first pulls the joints towards 0 (on a
  youBot just started that is where the arm rests);
* each joint follows its sample with a velocity command from a PID on the position error
  (youbot-manipulator.cfg: P 20, I 1 (joint 4: 10), D 0; upstream's "integral" is the last two
  errors times the EtherCAT cycle); no tolerance is checked; the goal succeeds (error_code 0,
  "trajectory successful") once every joint's last segment has ended, and the joints then hold
  (velocity 0);
* cancel: every joint stops at once (velocity 0) and the goal, if it is the active one, is
  cancelled.
"""
import math
from collections import namedtuple

ARM_DOF = 5

Segment = namedtuple("Segment", "start duration coef")
Segment.__doc__ = "start (s, controller clock), duration (s), quintic coefficients c0..c5."

# youbot_driver's config/youbot-manipulator.cfg [Joint_n] trajectory_controller_* and
# youbot-ethercat.cfg EtherCATUpdateRate_[usec] (lab.yaml's driver section may override)
DEFAULT_GAINS = {"p": 20.0, "i": 1.0, "d": 0.0, "i_max": 1000.0, "i_min": -1000.0}
DEFAULT_CYCLE_S = 0.001


def check_goal(joint_names, points, arm_joints):
    """None if the driver accepts a goal with these ``joint_names`` and ``points`` (each with
    ``positions``, ``velocities``, ``accelerations``) for an arm with joints ``arm_joints``,
    otherwise the driver's reason for rejecting it."""
    dof = len(arm_joints)
    if len(joint_names) != dof:
        return ("Trajectory is malformed! Goal has %d joint names, but only %d joints are supported"
                % (len(joint_names), dof))
    for name in arm_joints:
        if name not in joint_names:
            return "Trajectory is malformed! Joint %s is missing in the goal" % name
    for p in points:
        if len(p.positions) != dof or len(p.velocities) != dof or len(p.accelerations) != dof:
            return ("A trajectory point is malformed! %d positions, velocities and accelerations must be "
                    "provided" % dof)
    return None


def quintic(p0, v0, a0, p1, v1, a1, t):
    """Coefficients c0..c5 of the quintic from (p0, v0, a0) to (p1, v1, a1) in time t
    (JointTrajectoryController::getQuinticSplineCoefficients; t = 0: the end state)."""
    if t == 0.0:
        return [p1, v1, 0.5 * a1, 0.0, 0.0, 0.0]
    t2, t3, t4, t5 = t ** 2, t ** 3, t ** 4, t ** 5
    return [p0, v0, 0.5 * a0,
            (-20.0 * p0 + 20.0 * p1 - 3.0 * a0 * t2 + a1 * t2 - 12.0 * v0 * t - 8.0 * v1 * t) / (2.0 * t3),
            (30.0 * p0 - 30.0 * p1 + 3.0 * a0 * t2 - 2.0 * a1 * t2 + 16.0 * v0 * t + 14.0 * v1 * t) / (2.0 * t4),
            (-12.0 * p0 + 12.0 * p1 - a0 * t2 + a1 * t2 - 6.0 * v0 * t - 6.0 * v1 * t) / (2.0 * t5)]


def sample(coef, duration, t):
    """(position, velocity, acceleration) of a segment at t s after its start, held at its ends
    with velocity and acceleration 0 outside [0, duration] (sampleSplineWithTimeBounds)."""
    if t < 0.0 or t > duration:
        tt = 0.0 if t < 0.0 else duration
        return sum(c * tt ** k for k, c in enumerate(coef)), 0.0, 0.0
    pos = sum(c * t ** k for k, c in enumerate(coef))
    vel = sum(k * c * t ** (k - 1) for k, c in enumerate(coef) if k >= 1)
    acc = sum(k * (k - 1) * c * t ** (k - 2) for k, c in enumerate(coef) if k >= 2)
    return pos, vel, acc


class Pid:
    """youbot_driver's PidController::updatePid(error, error_dot, dt): command = -(p e + i I + d e'),
    where its "integral" I is dt_ms x (this error + the last one), clamped through i_max / i_min."""

    def __init__(self, p, i, d, i_max, i_min):
        self.p, self.i, self.d, self.i_max, self.i_min = p, i, d, i_max, i_min
        self.last_i_error = 0.0

    def update(self, error, error_dot, dt):
        dt_ms = dt * 1000.0
        if dt_ms == 0.0 or not math.isfinite(error) or not math.isfinite(error_dot):
            return 0.0
        i_error = self.last_i_error + dt_ms * error
        self.last_i_error = dt_ms * error
        i_term = min(self.i_max, max(self.i_min, self.i * i_error))
        return -self.p * error - i_term - self.d * error_dot


class JointTrajectoryController:
    """One joint's trajectory controller (youbot_driver JointTrajectoryController), on a clock in
    seconds that the caller passes in (lab_sim: sim time)."""

    def __init__(self, now, gains=None, cycle_s=DEFAULT_CYCLE_S):
        g = dict(DEFAULT_GAINS, **(gains or {}))
        self.pid = Pid(g["p"], g["i"], g["d"], g["i_max"], g["i_min"])
        self.cycle_s = float(cycle_s)
        self.segments = [Segment(now, 0.0, [0.0] * 6)]   # upstream's dummy: angle 0
        self.active = False

    def set_trajectory(self, start, points, now):
        """Points [(time_from_start, position, velocity, acceleration)] from ``start`` on; raises
        ValueError for no points ("Invalid trajectory", the goal is still accepted upstream)."""
        if not points:
            raise ValueError("Invalid trajectory")
        prev = self.segments
        first = -1
        while first + 1 < len(prev) and prev[first + 1].start <= now:
            first += 1
        last = -1
        while last + 1 < len(prev) and prev[last + 1].start < now:
            last += 1
        first = min(first, last)
        new = [prev[i] for i in range(max(first, 0), last + 1)] or [prev[-1]]
        end = new[-1]
        p0, v0, a0 = sample(end.coef, end.duration, math.inf)   # upstream samples past its end
        times = [float(p[0]) for p in points]
        for i, (tfs, p1, v1, a1) in enumerate(points):
            d = times[0] if i == 0 else times[i] - times[i - 1]
            new.append(Segment(start + tfs, d, quintic(p0, v0, a0, p1, v1, a1, d)))
            p0, v0, a0 = p1, v1, a1
        self.segments = new
        self.active = True

    def cancel(self, now):
        """cancelCurrentTrajectory: a dummy segment from now (the next update ends it: velocity 0)."""
        self.segments = [Segment(now, 0.0, [0.0] * 6)]

    def update(self, now, position, velocity):
        """Velocity command (rad/s) for the joint at ``position`` / ``velocity``, or None while the
        controller is inactive (or has no segment yet); 0.0 when the trajectory just ended."""
        if not self.active:
            return None
        segs = self.segments
        seg = -1
        while seg + 1 < len(segs) and segs[seg + 1].start < now:
            seg += 1
        if seg == -1:
            return None
        s = segs[seg]
        if seg == len(segs) - 1 and s.start + s.duration < now:
            self.active = False
            return 0.0
        target, target_v, _ = sample(s.coef, s.duration, now - s.start)
        return self.pid.update(position - target, velocity - target_v, self.cycle_s)


def goal_points(points):
    """Per joint [(time_from_start s, position, velocity, acceleration)] from trajectory points
    (``time_from_start`` with ``to_sec()`` or a number), index order as upstream."""
    def secs(t):
        return float(t.to_sec()) if hasattr(t, "to_sec") else float(t)
    return [[(secs(p.time_from_start), float(p.positions[j]), float(p.velocities[j]), float(p.accelerations[j]))
             for p in points] for j in range(ARM_DOF)]
