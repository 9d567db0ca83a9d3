"""The youBot arm's own actions (SPEC §5, §10), run by :class:`rats_youbot.member.ArmMember`
(``self.member``; joint vectors in the driver convention, rad; poses in ``<robot>/arm_link_0`` =
"local"):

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
The member provides what they move with: ``arm_locked``/``locked``, ``require_q``/``current_q``/
``intended_q``, ``move_arm``, ``gripper_watcher``, ``before_motion``, ``goal_pose``, ``fail``,
``holding``, ``config`` (:data:`rats_youbot.member.MEMBER_DEFAULTS`), ``lower``/``upper``.
"""

import numpy as np

import rats_ik
from rats import Action, RatsError
from rats_msgs.error_codes import ErrorCode

from rats_youbot import arm as A

COST_OVERHEAD = 0.5          # s per motion: command latency, settling
GRIPPER_TIME = 1.0           # s, open or close (0.0115 m at ~0.02 m/s, plus settling)

_NUM = {"type": "number"}
POSE_SCHEMA = {
    "oneOf": [
        {"type": "array", "items": _NUM, "minItems": 6, "maxItems": 6},
        {"type": "array", "minItems": 4, "maxItems": 4,
         "items": {"type": "array", "items": _NUM, "minItems": 4, "maxItems": 4}},
    ]
}
EMPTY_SCHEMA = {"type": "object", "additionalProperties": False, "properties": {}}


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


def tool_points(Q):
    """Tool points (N, 3) in arm_link_0 of joint vectors Q (N, 5)."""
    return rats_ik.fk_batch(np.asarray(Q, float))[:, :3, 3]


def pose_list(T):
    return [round(float(v), 6) for v in rats_ik.pose_to_xyzrpy(T)]


def qlist(q):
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
        return {"q": qlist(res.q), "resends": res.resends, "time": round(res.elapsed, 3)}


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
            out.update({"config": config, "pose": pose_list(reached),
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
                via = A.via_points(prev, q, tool_points, tol)
                # one motion for the light: announced before the first waypoint, again only after
                # a waypoint that stalled (re-sent: the arm stood still, the light may have gone green);
                # the waypoints it passes need no settle time, the last one settles
                res = m.move_arm(q, ctx, progress_range=(i / n, (i + 1) / n), what="waypoint %d/%d" % (i + 1, n), via=via,
                                 settle=None if i == n - 1 else 0.0, announce=i == 0 or res.resends > 0)
                prev = q
                resends += res.resends
                elapsed += res.elapsed
            q_end = res.q if res is not None else q_now
            return {"q": qlist(q_end), "waypoints": n, "resends": resends, "time": round(elapsed, 3),
                    "pose": pose_list(rats_ik.fk(q_end)), "target": pose_list(T1)}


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
                                % (m.id, qlist(res.q)))
            holding = (not self.opening) and m.gripper_watcher().holding(res.q)
            m.holding = holding
            # one line per gripper motion: what a dropped object's log has to show afterwards
            m.log.info("%s: gripper %s: %s, width %.4f m (fingers %s) after %.2f s, %d re-send(s)" % (
                m.id, "open" if self.opening else "close", "holding" if holding else res.reason,
                float(np.sum(res.q)), qlist(res.q), res.elapsed, res.resends))
            ctx.feedback(1.0, "gripper %s" % ("open" if self.opening else ("holding" if holding else "closed")))
            return {"fingers": qlist(res.q), "width": round(float(np.sum(res.q)), 6), "holding": holding}


class GripperOpen(GripperAction):
    id = "gripper_open"
    description = "open both fingers fully (0.0115 m each)"
    opening = True


class GripperClose(GripperAction):
    id = "gripper_close"
    description = "close the fingers towards zero; they stop on the object (result: holding)"
    opening = False


ACTION_CLASSES = (Candle, Fold, MoveJoints, MoveToPose, Approach, GripperOpen, GripperClose)
