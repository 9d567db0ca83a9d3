"""Arm and gripper control against the youbot driver topics, without ROS (SPEC §5, §10).

The driver's position commands have no feedback, so :class:`ArmWatcher` sends one command and
watches the joint states until every joint is within ``tolerance`` of the target AND the sum of
squared errors is at most ``sum_sq_tolerance``. When the arm stalls short of the target (no
joint moved more than ``stall_motion`` in ``stall_time``) the same command is sent again, up to
``max_resends`` times; the motion times out after ``timeout_factor`` × (largest |Δq| /
``velocity``) + ``timeout_margin`` (motion time: sim time in the lab). Every motion-time wait also
has a wall-clock bound (``wall_factor`` × timeout + ``wall_margin``), and a clock that stops
advancing for ``clock_stall`` wall seconds (a dead simulator) or joint states older than
``state_timeout`` wall seconds (a dead driver) end the wait with a HARDWARE failure.

Beyond the thesis (parameters): ``settle_time`` — the readings must stay within tolerance this
long (an arm swinging through the target is not "reached"). A re-send is always the same
target: the youBot's joint controllers hold position to a few encoder ticks, and lab_sim's arms
(since Dummy no longer touches its table) settle within 1.3 mrad of every target, so there is no
droop to correct (the former ``correct_droop`` hid that contact bug).

Limits are checked BEFORE anything is sent (:func:`check_arm_limits`, the driver limits of
rats_ik): strict, like the real driver's (it refuses a setpoint ON a limit), and holds are clipped
``rats_ik.LIMIT_MARGIN`` inside them (:func:`clip_inside`).

The watcher takes plain callables, so unit tests drive it with a fake arm and a fake clock:

    w = ArmWatcher(send=lambda q: pub.publish(arm_command(q)),
                   joints=lambda: (q_now_array, wall_stamp),   # or None before the first reading
                   clock=RosClock())                           # now() motion time, wall(), sleep(s)
    result = w.move(q_target, cancel=ctx.cancel_requested, progress=lambda f, q: ...)
    result.reached, result.reason, result.q, result.resends

Messages (:func:`arm_command`, :func:`gripper_command`) are ``brics_actuator/JointPositions``
with joint_uri ``arm_joint_1..5`` (unit ``rad``) and ``gripper_finger_joint_l/_r`` (unit ``m``).
"""
import collections
import time

import numpy as np

from ros_helpers import params
from youbot_lab_description import geometry as _geometry

ARM_JOINTS = tuple("arm_joint_%d" % i for i in range(1, 6))
FINGERS = ("gripper_finger_joint_l", "gripper_finger_joint_r")
# from rats_ik's geometry file (config/youbot_arm.yaml), as lab_sim's driver limits
GRIPPER_MIN, GRIPPER_MAX = _geometry.gripper_travel()   # m per finger: closed 0, open 0.0115 (~23 mm apart)
VELOCITY_LIMIT = _geometry.velocity_limit()             # rad/s, every joint (SPEC §2: π/2; the watcher's velocity)

# config/arm.yaml: every ~param of the watchers, its unit (the gripper's under ~gripper/)
WATCHER_DEFAULTS = params.declared("rats_youbot", "arm")
GRIPPER_DEFAULTS = params.declared("rats_youbot", "arm", namespace="gripper/")

# reasons a motion ends
REACHED = "reached"
TIMEOUT = "timeout"            # motion-time timeout
WALL_TIMEOUT = "wall_timeout"  # the wall-clock bound
STALLED = "stalled"            # stalled again after max_resends
CANCELED = "canceled"
NO_STATE = "no_joint_states"   # driver unreachable / silent
CLOCK_STOPPED = "clock_stopped"
STOPPED = "stopped"            # gripper: fingers stopped short of the target (on an object)

MoveResult = collections.namedtuple("MoveResult", "reached reason q target resends elapsed max_error sum_sq")
MoveResult.__doc__ = """Outcome of one watched motion: reached (bool), reason (REACHED, TIMEOUT, ...),
q (last joint reading or None), target, resends (how often the command was sent again), elapsed
(motion-time s), max_error (rad or m), sum_sq (rad²)."""


class LimitError(ValueError):
    """A target outside the driver limits (or not finite); nothing was sent."""


# ---- limits and conversions --------------------------------------------------------------------
def as_joints(q, n=5, what="q"):
    """A float array of n finite values, or ValueError with a message."""
    try:
        a = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("%s must be %d numbers, got %r" % (what, n, q))
    if a.shape != (n,):
        raise ValueError("%s must be %d numbers, got shape %s" % (what, n, a.shape))
    if not np.isfinite(a).all():
        raise ValueError("%s contains NaN or infinity: %s" % (what, a.tolist()))
    return a


def check_arm_limits(q, lower, upper, names=ARM_JOINTS):
    """Raise LimitError naming every joint of q not strictly inside (lower, upper) (rad), as the
    driver refuses them (JointLimitMonitor); return q as array."""
    try:
        q = as_joints(q, len(names), "joint target")
    except ValueError as e:
        raise LimitError(str(e))
    lower, upper = np.asarray(lower, float), np.asarray(upper, float)
    bad = ["%s = %.9g rad not in (%.9g, %.9g)" % (n, v, lo, hi)
           for n, v, lo, hi in zip(names, q, lower, upper) if not lo < v < hi]
    if bad:
        raise LimitError("beyond the driver limits (nothing sent): " + "; ".join(bad))
    return q


def clip_inside(q, lower, upper):
    """q clipped at least rats_ik.LIMIT_MARGIN inside the driver's strict limits (rad)."""
    import rats_ik
    m = rats_ik.LIMIT_MARGIN
    return np.clip(np.asarray(q, float), np.asarray(lower, float) + m, np.asarray(upper, float) - m)


def check_gripper(left, right):
    """Raise LimitError unless both finger targets are finite and in [0, 0.0115] m."""
    try:
        v = as_joints([left, right], 2, "finger targets")
    except ValueError as e:
        raise LimitError(str(e))
    bad = ["%s = %.5f m not in [%.4f, %.4f]" % (n, x, GRIPPER_MIN, GRIPPER_MAX)
           for n, x in zip(FINGERS, v) if not GRIPPER_MIN <= x <= GRIPPER_MAX]
    if bad:
        raise LimitError("gripper target beyond the driver limits (nothing sent): " + "; ".join(bad))
    return v


def motion_timeout(q_from, q_to, cfg=None):
    """timeout_factor × (largest |Δq| / velocity) + timeout_margin (s, motion time)."""
    c = dict(WATCHER_DEFAULTS, **(cfg or {}))
    dq = float(np.max(np.abs(np.asarray(q_to, float) - np.asarray(q_from, float))))
    return c["timeout_factor"] * dq / c["velocity"] + c["timeout_margin"]


def motion_time(q_from, q_to, velocity=VELOCITY_LIMIT):
    """Estimated duration (s) of a joint motion at the velocity limit: largest |Δq| / velocity."""
    return float(np.max(np.abs(np.asarray(q_to, float) - np.asarray(q_from, float)))) / velocity


def errors(q, target):
    """(largest |Δq|, Σ Δq²)."""
    d = np.asarray(q, float) - np.asarray(target, float)
    return float(np.max(np.abs(d))), float(np.sum(d * d))


def within(q, target, tolerance, sum_sq_tolerance):
    m, s = errors(q, target)
    return m <= tolerance and s <= sum_sq_tolerance


# ---- linear motions through an unsynchronised driver ----------------------------------------------
def driver_path(q_from, q_to, samples=8):
    """Joint vectors (samples, 5) the arm passes on its way from ``q_from`` to ``q_to`` when every
    joint runs at the same top speed and stops at its own target (the youBot driver's joint
    controllers are not synchronised; lab_sim moves each setpoint at the velocity limit): the
    joint with the smallest step arrives first, the largest last."""
    q_from, q_to = np.asarray(q_from, float), np.asarray(q_to, float)
    d = q_to - q_from
    span = float(np.max(np.abs(d)))
    s = np.linspace(0.0, span, samples + 2)[1:-1]
    return q_from[None] + np.sign(d)[None] * np.minimum(np.abs(d)[None], s[:, None])


def _segment_distance(P, a, b):
    """Distances (N,) of points P (N, 3) from the segment a-b."""
    ab = b - a
    n = float(ab @ ab)
    t = np.zeros(len(P)) if n <= 0 else np.clip((P - a) @ ab / n, 0.0, 1.0)
    return np.linalg.norm(P - (a[None] + t[:, None] * ab[None]), axis=1)


def via_points(q_from, q_to, tool_points, tolerance, max_parts=64, samples=8):
    """Joint vectors to command on the way from ``q_from`` to ``q_to`` (``q_to`` itself not
    included) so that the tool point stays within ``tolerance`` (m) of the straight segment
    between their tool points although the driver moves every joint at its own pace
    (:func:`driver_path`): the step is cut into equal joint-space parts, their number doubled
    until every part's driver path (and its end) is within the tolerance, at most ``max_parts``.
    ``tool_points(Q (N, 5))`` → (N, 3) tool points (forward kinematics). Near a stretched arm a
    5 mm step of a linear approach can be 0.1 rad of the elbow and sweep the fingers 18 mm off
    the line (issue 10: Dummy's fingers into Rose's)."""
    q_from, q_to = np.asarray(q_from, float), np.asarray(q_to, float)
    a, b = (np.asarray(p, float) for p in tool_points(np.stack([q_from, q_to])))
    n = 1
    while True:
        ends = q_from[None] + (q_to - q_from)[None] * (np.arange(n + 1) / n)[:, None]
        Q = np.concatenate([driver_path(ends[k], ends[k + 1], samples) for k in range(n)] + [ends[1:-1]])
        if n >= max_parts or float(np.max(_segment_distance(np.asarray(tool_points(Q), float), a, b))) <= tolerance:
            return [e for e in ends[1:-1]]
        n *= 2


# ---- brics_actuator messages -------------------------------------------------------------------
def _brics():
    from brics_actuator.msg import JointPositions, JointValue
    return JointPositions, JointValue


def arm_command(q, names=ARM_JOINTS, stamp=None):
    """brics_actuator/JointPositions for the arm joints (unit rad). No limit check here."""
    JointPositions, JointValue = _brics()
    kw = {} if stamp is None else {"timeStamp": stamp}
    return JointPositions(positions=[JointValue(joint_uri=n, unit="rad", value=float(v), **kw)
                                     for n, v in zip(names, q)])


def gripper_command(left, right=None, stamp=None):
    """brics_actuator/JointPositions for both fingers (unit m, 0..0.0115 each)."""
    JointPositions, JointValue = _brics()
    right = left if right is None else right
    kw = {} if stamp is None else {"timeStamp": stamp}
    return JointPositions(positions=[JointValue(joint_uri=FINGERS[0], unit="m", value=float(left), **kw),
                                     JointValue(joint_uri=FINGERS[1], unit="m", value=float(right), **kw)])


def split_joint_state(names, positions):
    """(arm q (5,) or None, fingers (2,) or None) from a JointState's names and positions."""
    d = dict(zip(names, positions))
    arm = [d.get(n) for n in ARM_JOINTS]
    fing = [d.get(n) for n in FINGERS]
    return (np.array(arm, float) if None not in arm else None,
            np.array(fing, float) if None not in fing else None)


# ---- clocks ------------------------------------------------------------------------------------
class WallClock:
    """Motion time = wall time (a real robot without /clock)."""

    def now(self):
        return time.monotonic()

    def wall(self):
        return time.monotonic()

    def sleep(self, seconds):
        time.sleep(seconds)


# ---- the watcher -------------------------------------------------------------------------------
class _Wait:
    """The shared loop of arm and gripper waits: motion-time timeout, wall bound, dead clock,
    stale joint states, cancel."""

    def __init__(self, clock, cfg, timeout):
        self.clock, self.cfg = clock, cfg
        self.t0 = clock.now()
        self.w0 = clock.wall()
        self.timeout = timeout
        self.wall_bound = cfg["wall_factor"] * timeout + cfg["wall_margin"]
        self.last_t, self.last_t_wall = self.t0, self.w0

    def elapsed(self):
        return self.clock.now() - self.t0

    def check(self, reading, cancel):
        """None to keep waiting, else the reason to stop (CANCELED, NO_STATE, ...)."""
        if cancel is not None and cancel():
            return CANCELED
        t, w = self.clock.now(), self.clock.wall()
        if t != self.last_t:
            self.last_t, self.last_t_wall = t, w
        elif w - self.last_t_wall > self.cfg["clock_stall"]:
            return CLOCK_STOPPED
        if reading is None or w - reading[1] > self.cfg["state_timeout"]:
            if w - self.w0 > self.cfg["state_timeout"]:
                return NO_STATE
        if t - self.t0 > self.timeout:
            return TIMEOUT
        if w - self.w0 > self.wall_bound:
            return WALL_TIMEOUT
        return None


class ArmWatcher:
    """Send a joint target and block until reached, re-sending when stalled (SPEC §5, §10).

    ``send(q)``: publish one arm command (5 values, rad). ``joints()``: the newest reading as
    ``(q (5,), wall_stamp)`` or None. ``clock``: ``now()`` motion time (s), ``wall()`` monotonic
    wall time (s), ``sleep(s)`` wall sleep. ``lower``/``upper``: the driver limits (rad).
    ``config``: overrides of WATCHER_DEFAULTS.
    """

    def __init__(self, send, joints, clock=None, lower=None, upper=None, config=None):
        unknown = set(config or {}) - set(WATCHER_DEFAULTS)
        if unknown:
            raise ValueError("ArmWatcher: unknown parameters %s" % sorted(unknown))
        self.send = send
        self.joints = joints
        self.clock = clock or WallClock()
        if lower is None or upper is None:
            import rats_ik
            lower, upper = rats_ik.LOWER, rats_ik.UPPER
        self.lower, self.upper = np.asarray(lower, float), np.asarray(upper, float)
        self.cfg = dict(WATCHER_DEFAULTS, **(config or {}))

    def current(self):
        r = self.joints()
        return None if r is None else np.asarray(r[0], float)

    def move(self, target, cancel=None, progress=None, q_start=None, via=(), settle=None):
        """Watch one motion to ``target`` (5 rad). Raises LimitError (nothing sent) for a target
        beyond the limits; otherwise returns a MoveResult (reached or why not).

        ``cancel()`` → True stops the wait (the arm is then told to hold where it is);
        ``progress(fraction, q)`` is called on every reading. ``via``: joint vectors commanded
        first, one after the other, each for the time its largest step takes at ``velocity``
        (no wait for them to be reached: the joints move together through them, see
        :func:`via_points`). ``settle``: the settle time (s) of this motion instead of
        ``settle_time`` (0: reached as soon as inside the tolerance - a waypoint the arm passes)."""
        c = self.cfg
        settle_time = c["settle_time"] if settle is None else float(settle)
        target = check_arm_limits(target, self.lower, self.upper)
        via = [check_arm_limits(v, self.lower, self.upper) for v in via]
        reading = self.joints()
        start = np.asarray(reading[0], float) if reading is not None else (
            np.asarray(q_start, float) if q_start is not None else None)
        wait = _Wait(self.clock, c, self._timeout(start, target))
        ended = self._pass_via(via, start, target, wait, cancel)
        if ended is not None:
            return ended
        return self._watch(target, start, wait, cancel, progress, settle_time)

    def _timeout(self, start, target):
        """The motion-time timeout from ``start`` (None: no reading yet) to ``target``."""
        c = self.cfg
        if start is None:
            # no reading yet: the timeout cannot be computed from the distance; assume the worst
            span = self.upper - self.lower
            return c["timeout_factor"] * float(np.max(span)) / c["velocity"] + c["timeout_margin"]
        return motion_timeout(start, target, c)

    def _pass_via(self, via, start, target, wait, cancel):
        """Command each via point for the time its largest step takes at ``velocity``; the
        MoveResult when the wait ends on the way (cancel, a timeout, a dead driver), else None."""
        c = self.cfg
        prev = start
        for v in via:
            self.send(v)
            t_end = self.clock.now() + (errors(prev, v)[0] / c["velocity"] if prev is not None else 0.0)
            prev = v
            while self.clock.now() < t_end:
                reading = self.joints()
                why = wait.check(reading, cancel)
                if why is not None:
                    return self._ended(why, None if reading is None else np.asarray(reading[0], float), target, 0, wait)
                self.clock.sleep(c["period"])
        return None

    def _watch(self, target, start, wait, cancel, progress, settle_time):
        """Send ``target`` and watch the readings until it is reached (inside both tolerances for
        ``settle_time``) or the wait ends; stalled short of it, the same command again."""
        c = self.cfg
        command = target.copy()
        self.send(command)
        d0 = errors(start, target)[0] if start is not None else None
        resends, ref_q, ref_t, q, inside_since = 0, start, wait.t0, start, None
        while True:
            reading = self.joints()
            if reading is not None:
                q = np.asarray(reading[0], float)
                m, s = errors(q, target)
                d0 = m if d0 is None else d0
                if progress is not None:
                    progress(1.0 if d0 <= 0 else max(0.0, min(1.0, 1.0 - m / d0)), q)
                if m <= c["tolerance"] and s <= c["sum_sq_tolerance"]:
                    t = self.clock.now()
                    inside_since = t if inside_since is None else inside_since
                    if t - inside_since >= settle_time:
                        return MoveResult(True, REACHED, q, target, resends, wait.elapsed(), m, s)
                else:
                    inside_since = None
            why = wait.check(reading, cancel)
            if why is not None:
                return self._ended(why, q, target, resends, wait)
            if reading is not None:
                t = self.clock.now()
                if ref_q is None or np.max(np.abs(q - ref_q)) > c["stall_motion"]:
                    ref_q, ref_t = q, t
                elif t - ref_t >= c["stall_time"]:
                    if resends >= c["max_resends"]:
                        return self._result(STALLED, q, target, resends, wait)
                    resends += 1
                    self.send(command)
                    ref_q, ref_t = q, t
            self.clock.sleep(c["period"])

    def _ended(self, why, q, target, resends, wait):
        """The MoveResult of a wait that ended (``why``); a canceled arm holds where it is."""
        if why == CANCELED and q is not None:
            self._hold(q)
        return self._result(why, q, target, resends, wait)

    def _hold(self, q):
        """Command the current position (stop moving), clipped into the limits."""
        try:
            self.send(clip_inside(q, self.lower, self.upper))
        except Exception:
            pass

    @staticmethod
    def _result(why, q, target, resends, wait):
        m, s = errors(q, target) if q is not None else (float("nan"), float("nan"))
        return MoveResult(False, why, q, target, resends, wait.elapsed(), m, s)


class GripperWatcher:
    """Open/close the two fingers and wait until they reach the target or stop (on an object).

    ``send(left, right)``: publish one gripper command (m). ``fingers()``: ``((l, r), wall_stamp)``
    or None. ``clock`` as for :class:`ArmWatcher`.
    """

    def __init__(self, send, fingers, clock=None, config=None):
        unknown = set(config or {}) - set(GRIPPER_DEFAULTS)
        if unknown:
            raise ValueError("GripperWatcher: unknown parameters %s" % sorted(unknown))
        self.send = send
        self.fingers = fingers
        self.clock = clock or WallClock()
        self.cfg = dict(GRIPPER_DEFAULTS, **(config or {}))

    def holding(self, fingers):
        """True if fingers (l, r) stand on something at least holding_min_width wide (and are
        not fully open)."""
        if fingers is None:
            return False
        width = float(np.sum(fingers))
        return self.cfg["holding_min_width"] <= width < 2 * (GRIPPER_MAX - self.cfg["tolerance"]) - 1e-9

    def move(self, left, right=None, cancel=None):
        """MoveResult: reached (REACHED), stopped short of it (STOPPED, e.g. on the object; counts
        as reached=False) or a failure (TIMEOUT, NO_STATE, ...). LimitError before sending.
        Stopped = no finger moved more than ``stall_motion`` for ``stall_time`` once they moved;
        before they first moved, for ``start_time`` (the command re-sent every ``stall_time``)."""
        c = self.cfg
        right = left if right is None else right
        target = check_gripper(left, right)
        wait = _Wait(self.clock, c, c["timeout"])
        command = (float(target[0]), float(target[1]))
        self.send(*command)
        ref_f, ref_t, f, f0, resends = None, wait.t0, None, None, 0
        while True:
            reading = self.fingers()
            if reading is not None:
                f = np.asarray(reading[0], float)
                m, s = errors(f, target)
                if m <= c["tolerance"]:
                    return MoveResult(True, REACHED, f, target, resends, wait.elapsed(), m, s)
                t = self.clock.now()
                f0 = f if f0 is None else f0
                started = np.max(np.abs(f - f0)) > c["stall_motion"]
                if ref_f is None or np.max(np.abs(f - ref_f)) > c["stall_motion"]:
                    ref_f, ref_t = f, t
                elif t - ref_t >= (c["stall_time"] if started else max(c["start_time"], c["stall_time"])):
                    return MoveResult(False, STOPPED, f, target, resends, wait.elapsed(), m, s)
                elif not started and t - ref_t >= (resends + 1) * c["stall_time"]:
                    resends += 1
                    self.send(*command)
            why = wait.check(reading, cancel)
            if why is not None:
                return ArmWatcher._result(why, f, target, resends, wait)
            self.clock.sleep(c["period"])
