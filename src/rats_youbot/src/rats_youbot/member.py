"""The arm members Dummy and Rose (SPEC §5, §10): one generic :class:`ArmMember`, parametrised
by its member id / robot namespace.

Actions (params → result; joint vectors in the driver convention, rad; poses in
``<robot>/arm_link_0`` = "local"):

| id | params | result |
|---|---|---|
| ``candle``, ``fold`` | {} | ``{q, resends}`` (fold refuses while holding: PRECONDITION) |
| ``move_joints`` | ``{q: [5]}`` | ``{q, resends}``; beyond the driver limits → UNREACHABLE, nothing sent |
| ``move_to_pose`` | ``{pose: [x,y,z,roll,pitch,yaw] or 4×4, frame: "local", symmetric_gripper: false}`` | ``{q, config, pose, projected, resends}``; unreachable → UNREACHABLE, no motion |
| ``approach`` | ``{distance: 0.04, step: 0.005}`` (m along the gripper z axis; < 0 retreats) | ``{q, waypoints, pose}`` |
| ``gripper_open`` | {} | ``{fingers, width, holding: false}`` |
| ``gripper_close`` | {} | ``{fingers, width, holding}`` (stops on the object) |

Every action takes the arm lock (``member.lock("arm")``; the gripper actions ``"gripper"``),
reports progress, and has a read-only ``cost()`` (s, largest |Δq| / velocity limit + overhead).
``safe_state()``: fold when the gripper is empty, candle (and keep holding) when it holds.

The member talks to the arm through an ``io`` object (``joints()``, ``fingers()``,
``send_arm(q)``, ``send_gripper(l, r)``, ``clock``, ``lookup(target, source, timeout)``):
:class:`rats_youbot.ros_io.RosArmIO` on ROS, :class:`rats_youbot.testing.FakeIO` in unit tests.
"""

import threading
import time

import numpy as np

import rats_ik
from rats import Action, Member, RatsError
from rats_msgs.error_codes import ErrorCode

from rats_youbot import arm as A

COST_OVERHEAD = 0.5          # s per motion: command latency, settling
GRIPPER_TIME = 1.0           # s, open or close (0.0115 m at ~0.02 m/s, plus settling)

MEMBER_DEFAULTS = {
    "lock_timeout": 1.0,             # s wall: another goal holds the arm this long → BUSY
    "safe_lock_timeout": 30.0,       # s wall: safe_state() waits this long for the arm
    "approach_distance": 0.04,       # m, default of approach
    "approach_step": 0.005,          # m, waypoint spacing
    "feedback_period": 0.2,          # s wall between progress messages
    "projection_tolerance": 0.001,   # m / rad: a pose moved more than this by the 5-DOF projection is "projected"
    "linear_tolerance": 0.001,       # m: linear motions (approach, retreat) stay this close to their line between
                                     # waypoints although the driver's joints are not synchronised (arm.via_points)
    "require_light": True,           # every motion waits for the signal light's warn (PRECONDITION without it)
    "light_id": "signal_light",      # member id of the signal light
    "light_timeout": 60.0,           # s wall: bound of one warn (the blink is 5 s of sim time)
}

_NUM = {"type": "number"}
POSE_SCHEMA = {
    "oneOf": [
        {"type": "array", "items": _NUM, "minItems": 6, "maxItems": 6},
        {"type": "array", "minItems": 4, "maxItems": 4,
         "items": {"type": "array", "items": _NUM, "minItems": 4, "maxItems": 4}},
    ]
}
EMPTY_SCHEMA = {"type": "object", "additionalProperties": False, "properties": {}}

_FAIL_CODES = {
    A.TIMEOUT: ErrorCode.TIMEOUT,
    A.WALL_TIMEOUT: ErrorCode.TIMEOUT,
    A.STALLED: ErrorCode.HARDWARE,
    A.NO_STATE: ErrorCode.HARDWARE,
    A.CLOCK_STOPPED: ErrorCode.HARDWARE,
    A.CANCELED: ErrorCode.ABORTED_BY_CORE,
}
_FAIL_TEXT = {
    A.TIMEOUT: "did not reach the target in time",
    A.WALL_TIMEOUT: "did not reach the target within the wall-clock bound",
    A.STALLED: "stalled short of the target after re-sending the command",
    A.NO_STATE: "no joint states from the driver (driver unreachable?)",
    A.CLOCK_STOPPED: "the clock stopped advancing (simulator dead?)",
    A.CANCELED: "canceled; the arm holds where it is",
}


def to_pose_matrix(value):
    """[x, y, z, roll, pitch, yaw] or a 4×4 → 4×4 numpy (ValueError with a message)."""
    a = np.asarray(value, dtype=float)
    if a.shape == (6,):
        if not np.isfinite(a).all():
            raise ValueError("pose contains NaN or infinity")
        return rats_ik.pose(*a)
    if a.shape == (4, 4):
        if not np.isfinite(a).all():
            raise ValueError("pose contains NaN or infinity")
        R = a[:3, :3]
        if np.max(np.abs(R @ R.T - np.eye(3))) > 1e-6 or np.linalg.det(R) < 0:
            raise ValueError("pose rotation is not orthonormal and right-handed")
        if np.max(np.abs(a[3] - [0, 0, 0, 1])) > 1e-9:
            raise ValueError("pose last row must be [0, 0, 0, 1]")
        return a
    raise ValueError("pose must be [x, y, z, roll, pitch, yaw] or a 4x4 matrix, got shape %s" % (a.shape,))


def _tool_points(Q):
    """Tool points (N, 3) in arm_link_0 of joint vectors Q (N, 5)."""
    return rats_ik.fk_batch(np.asarray(Q, float))[:, :3, 3]


def _pose_list(T):
    return [round(float(v), 6) for v in rats_ik.pose_to_xyzrpy(T)]


def _qlist(q):
    return [round(float(v), 6) for v in q]


def plan_to_pose(member, what, ctx, default_frame, q_now, standoff=0.0, step=0.005, symmetric_gripper=False):
    """The one planner of the pose actions (``move_to_pose``, ``handover_prepare``): the goal's
    ``pose`` in its ``frame`` (:meth:`ArmMember.goal_pose`) → ``rats_ik.plan`` from ``q_now``.
    With ``standoff`` > 0 the plan starts ``standoff`` m back along the pose's approach (z) axis
    and continues linearly to the pose in ``step`` m waypoints. Returns (rats_ik plan with
    details, T_local of the pose, the planned local poses). Read-only; RatsError SCHEMA (not a
    pose), PRECONDITION (no tf), UNREACHABLE (naming the first pose out of reach)."""
    m = member
    T = m.goal_pose(ctx, what, default_frame)
    poses = [T]
    if standoff > 1e-9:
        pre = T.copy()
        pre[:3, 3] -= standoff * T[:3, 2]
        poses = [pre] + list(rats_ik.linear_path(pre, T, step))
    try:
        p = rats_ik.plan(q_now, poses, symmetric_gripper=symmetric_gripper, details=True)
    except rats_ik.UnreachableError as e:
        if len(poses) == 1:
            raise RatsError(ErrorCode.UNREACHABLE, "%s %s: %s" % (m.id, what, e))
        where = "the stand-off pose" if e.index == 0 else "the linear stretch (pose %d of %d)" % (e.index, len(poses) - 1)
        raise RatsError(ErrorCode.UNREACHABLE, "%s %s: %s is unreachable: %s" % (m.id, what, where, e))
    except ValueError as e:
        raise RatsError(ErrorCode.SCHEMA, "%s %s: %s" % (m.id, what, e))
    return p, T, poses


# ---- actions -----------------------------------------------------------------------------------
class ArmAction(Action):
    """Base of the arm actions: ``target(ctx, q_now)`` → joint vector; move with the watcher."""

    schema = EMPTY_SCHEMA

    def target(self, ctx, q_now):
        raise NotImplementedError

    def cost(self, ctx):
        """Read-only: largest |Δq| / velocity limit + overhead (s); from fold without joint states."""
        q_now = self.member.current_q(default=rats_ik.FOLD)
        return A.motion_time(q_now, self.target(ctx, q_now)) + COST_OVERHEAD

    def execute(self, ctx):
        m = self.member
        with m.arm_locked(ctx):
            q_now = m.require_q()
            q = self.target(ctx, q_now)
            res = m.move_arm(q, ctx)
            return self.result(res)

    def result(self, res):
        return {"q": _qlist(res.q), "resends": res.resends, "time": round(res.elapsed, 3)}


class Candle(ArmAction):
    id = "candle"
    description = "arm to the candle pose (straight up)"

    def target(self, ctx, q_now):
        return rats_ik.CANDLE


class Fold(ArmAction):
    id = "fold"
    description = "arm to the fold (rest) pose; refused while the gripper holds something"

    def target(self, ctx, q_now):
        if self.member.holding:
            raise RatsError(ErrorCode.PRECONDITION, "%s: the gripper holds an object; open it before folding"
                            % self.member.id)
        return rats_ik.FOLD


class MoveJoints(ArmAction):
    id = "move_joints"
    description = "arm to 5 joint angles (rad, youbot driver convention, fold = 0)"
    schema = {"type": "object", "required": ["q"], "additionalProperties": False,
              "properties": {"q": {"type": "array", "items": _NUM, "minItems": 5, "maxItems": 5}}}

    def target(self, ctx, q_now):
        m = self.member
        try:
            return A.check_arm_limits(ctx.params["q"], m.lower, m.upper)
        except A.LimitError as e:
            raise RatsError(ErrorCode.UNREACHABLE, "%s move_joints: %s" % (m.id, e))


class MoveToPose(ArmAction):
    id = "move_to_pose"
    description = "gripper tool point to a 6-D pose [x,y,z,roll,pitch,yaw] or 4x4 (local = <robot>/arm_link_0)"
    schema = {"type": "object", "required": ["pose"], "additionalProperties": False,
              "properties": {"pose": POSE_SCHEMA, "frame": {"type": "string", "default": "local"},
                             "symmetric_gripper": {"type": "boolean", "default": False}}}

    def plan(self, ctx, q_now):
        """(q, config, T_local) or RatsError; read-only."""
        p, T, _ = plan_to_pose(self.member, self.id, ctx, "local", q_now,
                               symmetric_gripper=bool(ctx.params.get("symmetric_gripper", False)))
        return p.q[0], p.configs[0], T

    def target(self, ctx, q_now):
        return self.plan(ctx, q_now)[0]

    def execute(self, ctx):
        m = self.member
        with m.arm_locked(ctx):
            q_now = m.require_q()
            q, config, T = self.plan(ctx, q_now)
            res = m.move_arm(q, ctx)
            reached = rats_ik.fk(q)
            dp, dr = rats_ik.pose_error(T, reached)
            tol = m.config["projection_tolerance"]
            out = self.result(res)
            out.update({"config": config, "pose": _pose_list(reached),
                        "projected": bool(np.max(np.abs(dp)) > tol or np.max(np.abs(dr)) > tol)})
            return out


class Approach(ArmAction):
    id = "approach"
    description = "move the gripper linearly along its z axis (default 4 cm in 5 mm steps; negative = retreat)"
    schema = {"type": "object", "additionalProperties": False,
              "properties": {"distance": {"type": "number", "minimum": -0.2, "maximum": 0.2},
                             "step": {"type": "number", "minimum": 0.001, "maximum": 0.05}}}

    def waypoints(self, ctx, q_now):
        m = self.member
        d = float(ctx.params.get("distance", m.config["approach_distance"]))
        step = float(ctx.params.get("step", m.config["approach_step"]))
        T0 = rats_ik.fk(m.intended_q(q_now))
        T1 = T0.copy()
        T1[:3, 3] = T0[:3, 3] + d * T0[:3, 2]
        if abs(d) < 1e-9:
            return np.zeros((0, 5)), T1
        path = rats_ik.linear_path(T0, T1, step)
        try:
            qs = rats_ik.plan(q_now, path)
        except rats_ik.UnreachableError as e:
            raise RatsError(ErrorCode.UNREACHABLE, "%s approach %.3f m: waypoint %d of %d: %s"
                            % (m.id, d, e.index + 1, len(path), e))
        return qs, T1

    def cost(self, ctx):
        q_now = self.member.current_q(default=rats_ik.CANDLE)
        qs, _ = self.waypoints(ctx, q_now)
        prev, t = q_now, 0.0
        for q in qs:
            t += A.motion_time(prev, q) + 0.1
            prev = q
        return t + COST_OVERHEAD

    def execute(self, ctx):
        m = self.member
        with m.arm_locked(ctx):
            q_now = m.require_q()
            qs, T1 = self.waypoints(ctx, q_now)
            n = len(qs)
            res, resends, elapsed = None, 0, 0.0
            prev, tol = m.intended_q(q_now), float(m.config["linear_tolerance"])
            for i, q in enumerate(qs):
                via = A.via_points(prev, q, _tool_points, tol)
                # one motion for the light: announced before the first waypoint, again only after
                # a waypoint that stalled (re-sent: the arm stood still, the light may have gone green);
                # the waypoints it passes need no settle time, the last one settles
                res = m.move_arm(q, ctx, progress_range=(i / n, (i + 1) / n), what="waypoint %d/%d" % (i + 1, n), via=via,
                                 settle=None if i == n - 1 else 0.0, announce=i == 0 or res.resends > 0)
                prev = q
                resends += res.resends
                elapsed += res.elapsed
            q_end = res.q if res is not None else q_now
            return {"q": _qlist(q_end), "waypoints": n, "resends": resends, "time": round(elapsed, 3),
                    "pose": _pose_list(rats_ik.fk(q_end)), "target": _pose_list(T1)}


class GripperAction(Action):
    schema = EMPTY_SCHEMA
    opening = True

    def cost(self, ctx):
        return GRIPPER_TIME

    def execute(self, ctx):
        m = self.member
        with m.locked("gripper", ctx):
            v = A.GRIPPER_MAX if self.opening else A.GRIPPER_MIN
            m.before_motion(ctx, "gripper")
            ctx.feedback(0.0, "%s gripper" % ("opening" if self.opening else "closing"))
            try:
                res = m.gripper_watcher().move(v, v, cancel=ctx.cancel_requested)
            except A.LimitError as e:
                raise RatsError(ErrorCode.PRECONDITION, str(e))
            if not res.reached and res.reason != A.STOPPED:
                m.fail(res, "gripper")
            if self.opening and not res.reached:
                raise RatsError(ErrorCode.HARDWARE, "%s: the gripper stopped at %s m before opening fully"
                                % (m.id, _qlist(res.q)))
            holding = (not self.opening) and m.gripper_watcher().holding(res.q)
            m.holding = holding
            # one line per gripper motion: what a dropped object's log has to show afterwards
            m.log.info("%s: gripper %s: %s, width %.4f m (fingers %s) after %.2f s, %d re-send(s)" % (
                m.id, "open" if self.opening else "close", "holding" if holding else res.reason,
                float(np.sum(res.q)), _qlist(res.q), res.elapsed, res.resends))
            ctx.feedback(1.0, "gripper %s" % ("open" if self.opening else ("holding" if holding else "closed")))
            return {"fingers": _qlist(res.q), "width": round(float(np.sum(res.q)), 6), "holding": holding}


class GripperOpen(GripperAction):
    id = "gripper_open"
    description = "open both fingers fully (0.0115 m each)"
    opening = True


class GripperClose(GripperAction):
    id = "gripper_close"
    description = "close the fingers towards zero; they stop on the object (result: holding)"
    opening = False


ACTION_CLASSES = (Candle, Fold, MoveJoints, MoveToPose, Approach, GripperOpen, GripperClose)


# ---- the member --------------------------------------------------------------------------------
class ArmMember(Member):
    """A youBot arm as a RATS member. ``io``: the arm I/O (see the module doc); with ``ros=True``
    :meth:`on_start` builds :class:`rats_youbot.ros_io.RosArmIO` from the ~params.
    ``config``: MEMBER_DEFAULTS overrides; ``watcher``/``gripper``: watcher overrides."""

    def __init__(self, member_id, io=None, ros=False, config=None, watcher=None, gripper=None):
        from rats_youbot.pickup import PICKUP_DEFAULTS, Pickup, Place
        super().__init__(member_id, actions=[cls(self) for cls in ACTION_CLASSES], tasks=[Pickup(self), Place(self)])
        # pickup/place settings (rats_youbot.pickup.PICKUP_DEFAULTS): config keys or ~params
        self.pickup_config = {k: (config or {}).get(k, v) for k, v in PICKUP_DEFAULTS.items()}
        self.held_object = self.held_grasp = None
        self.io = io
        self.ros = ros
        self.robot = member_id
        self.config = dict(MEMBER_DEFAULTS, **{k: v for k, v in (config or {}).items() if k not in self.pickup_config})
        self.watcher_config = dict(watcher or {})
        self.gripper_config = dict(gripper or {})
        self.lower, self.upper = rats_ik.LOWER.copy(), rats_ik.UPPER.copy()
        self._holding = None
        self.last_target = None
        from rats_youbot.handover import add_handover_actions   # late: rats_youbot.handover builds on this module
        add_handover_actions(self)

    def on_start(self):
        if not self.ros:
            return
        import rospy
        from ros_helpers.params import load_params
        from rats_youbot.ros_io import RosArmIO, read_params
        self.robot, cfg, wcfg, gcfg, topics = read_params(rospy, self.id, MEMBER_DEFAULTS)
        self.config.update(cfg)
        self.watcher_config.update(wcfg)
        self.gripper_config.update(gcfg)
        self.io = RosArmIO(self.robot, **topics)
        self.pickup_config.update(load_params(self.pickup_config, "~", rospy.get_param))
        rospy.loginfo("%s: arm of robot /%s (%s)", self.id, self.robot, ", ".join("%s=%s" % kv for kv in sorted(topics.items())))

    # -- state ---------------------------------------------------------------------------------
    def current_q(self, default=None):
        r = self.io.joints() if self.io is not None else None
        return np.asarray(r[0], float) if r is not None else (None if default is None else np.asarray(default, float))

    def require_q(self):
        """The current joints, or HARDWARE when the driver is silent (nothing is sent then). A
        member that has not heard its driver yet (just started beside it) waits for the first
        joint state up to the watcher's ``state_timeout`` (wall)."""
        r = self.io.joints() if self.io is not None else None
        limit = dict(A.WATCHER_DEFAULTS, **self.watcher_config)["state_timeout"]
        if r is None and self.io is not None:
            deadline = time.monotonic() + limit
            while r is None and time.monotonic() < deadline:
                time.sleep(0.01)
                r = self.io.joints()
        if r is None:
            raise RatsError(ErrorCode.HARDWARE, "%s: no joint states from the driver yet (is /%s's driver running?)"
                            % (self.id, self.robot))
        age = self.io.clock.wall() - r[1]
        if age > limit:
            raise RatsError(ErrorCode.HARDWARE, "%s: the newest joint state is %.1f s old (driver of /%s unreachable?); "
                            "not commanding" % (self.id, age, self.robot))
        return np.asarray(r[0], float)

    @property
    def holding(self):
        """True after gripper_close stopped on something, as long as the fingers still stand on it
        (closed below ``holding_min_width`` since = the object slipped out of them); unknown
        (after a start) is inferred from the finger width — a half-closed gripper counts as
        holding (candle is safe)."""
        f = self.io.fingers() if self.io is not None else None
        if self._holding is None:
            return bool(f is not None and self.gripper_watcher().holding(f[0]))
        if self._holding and f is not None and float(np.sum(f[0])) < self.gripper_watcher().cfg["holding_min_width"]:
            return False
        return self._holding

    @holding.setter
    def holding(self, value):
        self._holding = None if value is None else bool(value)

    def intended_q(self, q_now):
        """The last reached target while the arm is still within tolerance of it (the pose the
        arm is converging to), else q_now: linear motions start from the intended pose."""
        t = self.last_target
        c = dict(A.WATCHER_DEFAULTS, **self.watcher_config)
        if t is not None and A.within(q_now, t, c["tolerance"], c["sum_sq_tolerance"]):
            return t
        return np.asarray(q_now, float)

    def watcher(self):
        return A.ArmWatcher(self.io.send_arm, self.io.joints, self.io.clock, self.lower, self.upper,
                            self.watcher_config)

    def gripper_watcher(self):
        return A.GripperWatcher(self.io.send_gripper, self.io.fingers, self.io.clock, self.gripper_config)

    def goal_pose(self, ctx, action, default_frame):
        """The goal's ``pose`` (6-vector or 4x4) in the arm frame, from its ``frame`` (default
        ``default_frame``): SCHEMA when it is no pose, PRECONDITION when tf has no transform."""
        try:
            T = to_pose_matrix(ctx.params["pose"])
        except ValueError as e:
            raise RatsError(ErrorCode.SCHEMA, "%s %s: %s" % (self.id, action, e))
        return self.to_local(T, ctx.params.get("frame", default_frame))

    def to_local(self, T, frame):
        local = getattr(self.io, "local_frame", "arm_link_0")
        if frame in ("local", "", local):
            return T
        try:
            T_local_frame = self.io.lookup(local, frame, 2.0)
        except Exception as e:
            raise RatsError(ErrorCode.PRECONDITION, "%s: cannot transform %s into %s: %s" % (self.id, frame, local, e))
        return np.asarray(T_local_frame, float) @ T

    # -- locks ---------------------------------------------------------------------------------
    def lock(self, name):
        """Re-entrant: pickup/place hold the arm while they run the member's own arm actions in
        the same thread; another goal still gets BUSY."""
        with self._locks_guard:
            lk = self._locks.get(name)
            if lk is None:
                lk = self._locks[name] = threading.RLock()
            return lk

    def locked(self, name, ctx=None, timeout=None):
        member = self
        lk = self.lock(name)
        timeout = self.config["lock_timeout"] if timeout is None else timeout

        class _Held:
            def __enter__(self_):
                if not lk.acquire(timeout=max(0.0, float(timeout))):
                    raise RatsError(ErrorCode.BUSY, "%s: the %s is busy with another goal" % (member.id, name))
                return self_

            def __exit__(self_, *exc):
                lk.release()
                return False
        return _Held()

    def arm_locked(self, ctx=None):
        return self.locked("arm", ctx)

    # -- motion --------------------------------------------------------------------------------
    def before_motion(self, ctx, what):
        """Announce a motion (``what``: "arm", "gripper", "base") to the signal light and block
        until it may start (SPEC §10): the light's ``warn {robot, what}`` — a 5 s yellow blink when
        every robot is still, at once inside a red episode. Called before every arm, gripper and
        base motion. Returns the light's answer, or None when it was not asked / not awaited.

        * ``~require_light`` false: no announcement (tests about something else, a lab without
          a light); nothing is asked.
        * No light, or the light failed → RatsError(PRECONDITION), nothing moves. A canceled
          goal stays ABORTED_BY_CORE.
        * ``ctx`` None (the safe state: fold after inactivity, candle when the core is gone):
          safety must not depend on the light, nor wait for a blink (safe within 10 s): an
          ``urgent`` warn (the light turns red at once) goes out from a background thread and
          the motion starts without waiting for it; the light also sees the motion itself.
        """
        if not self.config["require_light"]:
            return None
        light = self.config["light_id"]
        params = {"robot": self.robot, "what": what}
        timeout = self.config["light_timeout"]
        if ctx is None:
            caller = self.caller
            if caller is not None:
                def announce():
                    try:
                        caller(light, "warn", dict(params, urgent=True), min(timeout, 5.0), None)
                    except Exception as e:  # noqa: BLE001 - the safe state goes ahead regardless
                        self.log.warn("%s: safe state: %s motion not announced to %s (%s)" % (self.id, what, light, e))
                threading.Thread(target=announce, name="announce-safe-motion", daemon=True).start()
            return None
        try:
            return ctx.call(light, "warn", params, timeout=timeout)
        except RatsError as e:
            if e.code == ErrorCode.ABORTED_BY_CORE:
                raise
            raise RatsError(ErrorCode.PRECONDITION, "%s: no %s motion without the signal light %r (%s); "
                            "~require_light false moves without it" % (self.id, what, light, e.message))

    def move_arm(self, q, ctx=None, progress_range=(0.0, 1.0), what="moving", via=(), settle=None, announce=True):
        """Watch one arm motion (through the joint vectors ``via`` first, see ArmWatcher.move);
        RatsError on any failure. Returns the MoveResult. ``settle``: ArmWatcher.move's (None:
        the watcher's settle_time); ``announce`` false: the motion continues one the light was
        told of (the next waypoint of a linear motion) and is not announced again."""
        lo, hi = progress_range
        last = [-1e9]

        def progress(f, q_now):
            now = self.io.clock.wall()
            if ctx is not None and (now - last[0] >= self.config["feedback_period"] or f >= 1.0):
                last[0] = now
                ctx.feedback(lo + (hi - lo) * f, what, q=_qlist(q_now))

        if announce:
            self.before_motion(ctx, "arm")
        try:
            res = self.watcher().move(q, cancel=ctx.cancel_requested if ctx is not None else None,
                                      progress=progress, via=via, settle=settle)
        except A.LimitError as e:
            raise RatsError(ErrorCode.UNREACHABLE, "%s: %s" % (self.id, e))
        if not res.reached:
            self.last_target = None
            self.fail(res, "arm")
        self.last_target = np.asarray(res.target, float)
        return res

    def fail(self, res, what):
        code = _FAIL_CODES.get(res.reason, ErrorCode.HARDWARE)
        detail = "" if res.q is None else " (largest error %.4f, %d re-sends, %.1f s)" % (res.max_error, res.resends, res.elapsed)
        raise RatsError(code, "%s %s: %s%s" % (self.id, what, _FAIL_TEXT.get(res.reason, res.reason), detail),
                        {"reason": res.reason})

    def safe_state(self):
        """Holding → candle and keep holding; empty → fold (SPEC §10). RatsError if it failed."""
        if self.io is None:
            return
        target = rats_ik.CANDLE if self.holding else rats_ik.FOLD
        name = "candle (holding)" if self.holding else "fold"
        try:
            with self.locked("arm", timeout=self.config["safe_lock_timeout"]):
                self.move_arm(target, None, what="safe state: " + name)
        except RatsError as e:
            self.log.error("%s: safe state %s failed: %s" % (self.id, name, e.message))
            raise   # the `safe` action reports it; the runtime's call_safe_state logs and goes on

