"""The arm members Dummy and Rose (SPEC §5, §10): one generic :class:`ArmMember`, parametrised
by its member id / robot namespace, assembled from

* its arm actions (:mod:`rats_youbot.arm_actions`: candle, fold, move_joints, move_to_pose,
  approach, gripper_open, gripper_close),
* the member side of the handover (:mod:`rats_youbot.handover_actions`: arm_base,
  handover_prepare, handover_approach, handover_retreat),
* the tasks pickup and place (:mod:`rats_youbot.pickup`).

The member holds what the actions move with: the arm lock, the watchers, the signal light's
announcement (``before_motion``), the holding state. ``safe_state()``: fold when the gripper is
empty, candle (and keep holding) when it holds.

The member talks to the arm through an ``io`` object (``joints()``, ``fingers()``,
``send_arm(q)``, ``send_gripper(l, r)``, ``clock``, ``lookup(target, source, timeout)``):
:class:`rats_youbot.ros_io.arm.RosArmIO` on ROS (``start``: :func:`rats_youbot.ros_io.arm.start_arm`
wires it when the node starts), :class:`rats_youbot.testing.FakeIO` in unit tests.
"""

import threading
import time

import numpy as np

import rats_ik
from rats import Member, RatsError
from rats_msgs.error_codes import ErrorCode
from ros_helpers import params

from rats_youbot import arm as A
from rats_youbot import arm_actions, handover_actions
from rats_youbot.arm_actions import qlist, to_pose_matrix
from rats_youbot.pickup import PICKUP_DEFAULTS, Pickup, Place

MEMBER_DEFAULTS = params.declared("rats_youbot", "arm_member")   # config/arm_member.yaml: every ~param, its unit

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


class ArmMember(Member):
    """A youBot arm as a RATS member. ``io``: the arm I/O (see the module doc); ``start``: called
    with the member by :meth:`on_start` (after the node's init_node) to wire its ROS side and read
    its ~params (:func:`rats_youbot.ros_io.arm.start_arm`); None in unit tests. ``config``:
    MEMBER_DEFAULTS and PICKUP_DEFAULTS overrides; ``watcher``/``gripper``: watcher overrides."""

    #: the member drives a base: pickup corrects with ``move_base`` (RoseMember: True)
    mobile = False
    #: m: pickup's base correction takes a ``move_base`` whose estimate ends this close to its target
    #: as driven (its ``accept``); None: move_base's own. RoseMember: her ``~drive_accept``.
    base_accept = None

    def __init__(self, member_id, io=None, start=None, config=None, watcher=None, gripper=None):
        actions = [cls(self) for cls in arm_actions.ACTION_CLASSES + handover_actions.ACTION_CLASSES]
        super().__init__(member_id, actions=actions, tasks=[Pickup(self), Place(self)])
        # pickup/place settings (rats_youbot.pickup.PICKUP_DEFAULTS): config keys or ~params
        self.pickup_config = {k: (config or {}).get(k, v) for k, v in PICKUP_DEFAULTS.items()}
        self.held_object = self.held_grasp = None
        self.io = io
        self.start = start
        self.robot = member_id
        self.config = dict(MEMBER_DEFAULTS, **{k: v for k, v in (config or {}).items() if k not in self.pickup_config})
        self.watcher_config = dict(watcher or {})
        self.gripper_config = dict(gripper or {})
        self.lower, self.upper = rats_ik.LOWER.copy(), rats_ik.UPPER.copy()
        self._holding = None
        self.last_target = None

    def on_start(self):
        if self.start is not None:
            self.start(self)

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

    def lookup(self, target, source, timeout=2.0):
        """The latest 4x4 ``source`` -> ``target`` (the I/O's tf; RoseMember: map from her localizer)."""
        return np.asarray(self.io.lookup(target, source, timeout), float)

    def to_local(self, T, frame):
        local = getattr(self.io, "local_frame", "arm_link_0")
        if frame in ("local", "", local):
            return T
        try:
            T_local_frame = self.lookup(local, frame)
        except Exception as e:
            raise RatsError(ErrorCode.PRECONDITION, "%s: cannot transform %s into %s: %s" % (self.id, frame, local, e))
        return T_local_frame @ T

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
                ctx.feedback(lo + (hi - lo) * f, what, q=qlist(q_now))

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

