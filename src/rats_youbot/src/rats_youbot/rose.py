"""The member ``rose``: Rose's arm (:class:`rats_youbot.member.ArmMember`) plus her base.

| id | params | result |
|---|---|---|
| ``move_base`` | ``{x, y}`` (map, m), ``tolerance`` (0.02 m), ``max_moves`` (5), ``accept`` (m) | ``{x, y, yaw, moves, odom_error: [dx, dy], distance, reached, time, source}`` |
| ``loc`` | {} | ``{x, y, yaw, frame: "map", source, covariance (3×3: x, y, yaw)}`` |
| ``drive_to_object`` | ``{object}`` (memory path), ``tolerance`` | ``move_base``'s result of the last leg with ``odom_error``, ``moves``, ``distance``, ``time`` summed over the legs, ``target``, ``legs``, ``spot``, ``object_xy`` |

``drive_to_object`` reads ``<object>/position`` (e.g. Hawk's) and brings the object to the arm's
``~pickup_spot`` (:mod:`rats_youbot.drive_target`: the nearest clear spot, a straight or
L-shaped drive that never sweeps the footprint over the object); MISSING_PARAM without a
position, UNREACHABLE when no spot can be driven to (nothing moves). A leg whose estimate ends
within ``~drive_accept`` (0.10 m) of its target after ``max_moves`` counts as driven: the object
stays well inside Eye's 50 × 60 cm field and the pickup measures it and corrects (≤ 10 attempts);
``move_base``'s ``accept`` says so (``reached`` false).

``move_base`` drives without rotating (:mod:`rats_youbot.base`) on the estimate of
:mod:`rats_youbot.localization` (``~localizer``: ``fused`` | ``thesis``); ``odom_error`` is
the thesis' η, odometry minus the final estimate. A target that is not finite → SCHEMA; outside
the room minus Rose's footprint, into an obstacle (the table) or not reachable in a straight
line → UNREACHABLE; nothing moves then. Cancel stops the base at once (ABORTED_BY_CORE). Each
drive is announced first (``before_motion(ctx, "base")``, the signal light). Both actions write
the estimate to the memory at ``robots/<id>/pose``.

The base talks through an injected ``base_io`` (``send``, ``odom``, ``clock``) and a localizer
(:func:`rats_youbot.localization.make_localizer`): :class:`rats_youbot.ros_io.base.RosBaseIO` on ROS,
:class:`rats_youbot.base_testing.FakeBase` in unit tests.
"""
import math

import numpy as np

from rats import Action, RatsError
from rats_msgs.error_codes import ErrorCode
from ros_helpers.transforms import transform_matrix, yaw_quat

from rats_youbot import base as B
from rats_youbot import drive_target as D
from rats_youbot.arm_actions import EMPTY_SCHEMA
from rats_youbot.member import ArmMember

_BASE_CODES = {
    "SCHEMA": ErrorCode.SCHEMA,
    "UNREACHABLE": ErrorCode.UNREACHABLE,
    "CANCELED": ErrorCode.ABORTED_BY_CORE,
    "TIMEOUT": ErrorCode.TIMEOUT,
    "HARDWARE": ErrorCode.HARDWARE,
}

POSE_MEMORY_PATH = "robots/%s/pose"


def _r(v, n=4):
    return round(float(v), n)


class MoveBase(Action):
    id = "move_base"
    description = "drive Rose's base to (x, y) in map without rotating; laser-corrected until within tolerance"
    schema = {"type": "object", "required": ["x", "y"], "additionalProperties": False,
              "properties": {"x": {"type": "number"}, "y": {"type": "number"},
                             "tolerance": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.5},
                             "max_moves": {"type": "integer", "minimum": 1, "maximum": 20},
                             "accept": {"type": "number", "minimum": 0, "maximum": 0.5}}}

    def _target(self, ctx):
        m = self.member
        x, y = ctx.params["x"], ctx.params["y"]
        try:
            m.require_base().check_target(x, y)
        except B.BaseError as e:
            raise RatsError(_BASE_CODES[e.reason], "%s: %s" % (m.id, e.message))
        return float(x), float(y)

    def cost(self, ctx):
        """Read-only: planned drive time + settling (s); the target is not checked here."""
        m = self.member
        if m.localizer is None:
            return 1.0
        p = m.localizer.pose()
        x, y = ctx.params.get("x", p[0]), ctx.params.get("y", p[1])
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (x, y)):
            return 1.0
        cfg = B.holding_config(m.base_config) if m.holding else m.base_config
        bx, by = B.base_frame(x - p[0], y - p[1], p[2])
        return B.planned_time(bx, by, cfg) + cfg["settle_scans"] * 0.1 + 0.5

    def execute(self, ctx):
        m = self.member
        target = self._target(ctx)          # before the lock: a bad target never waits or moves
        with m.locked("base", ctx):
            driver = m.require_base()
            d0 = [None]

            def progress(f, remaining, move_no, p):
                now = m.base_io.clock.wall()
                if d0[0] is None or now - d0[0] >= m.config["feedback_period"]:
                    d0[0] = now
                    ctx.feedback(f, "move %d: %.3f m to go" % (move_no, remaining),
                                 pose=[_r(p[0]), _r(p[1]), _r(p[2])])

            try:
                res = driver.move(target, ctx.params.get("tolerance"), ctx.params.get("max_moves"),
                                  cancel=ctx.cancel_requested, progress=progress,
                                  before_drive=lambda n: m.before_motion(ctx, "base"), gentle=bool(m.holding),
                                  accept=ctx.params.get("accept"))
            except B.BaseError as e:
                driver.stop()
                raise RatsError(_BASE_CODES.get(e.reason, ErrorCode.HARDWARE), "%s: %s" % (m.id, e.message),
                                params=m.pose_dict())
            except BaseException:
                driver.stop()
                raise
            out = {"x": _r(res.x), "y": _r(res.y), "yaw": _r(res.yaw), "moves": res.moves,
                   "odom_error": [_r(res.odom_error[0]), _r(res.odom_error[1])],
                   "distance": _r(res.distance), "reached": bool(res.reached), "time": round(res.elapsed, 3),
                   "source": m.localizer.source}
            ctx.feedback(1.0, "at (%.3f, %.3f) after %d moves" % (res.x, res.y, res.moves))
            m.store_pose(ctx)
            return out


class Loc(Action):
    id = "loc"
    description = "Rose's base pose in map from the localization (odometry + laser wall lines)"
    schema = EMPTY_SCHEMA

    def cost(self, ctx):
        return 0.1

    def execute(self, ctx):
        m = self.member
        m.require_base()
        out = m.pose_dict()
        m.store_pose(ctx)
        return out


class DriveToObject(Action):
    id = "drive_to_object"
    description = ("drive next to an object (its memory position, e.g. Hawk's) so that it comes to the arm's "
                   "pickup spot; no rotation, around obstacles and the object itself")
    schema = {"type": "object", "required": ["object"], "additionalProperties": False,
              "properties": {"object": {"type": "string", "pattern": "^[a-z0-9_]+(/[a-z0-9_]+)*$"},
                             "tolerance": {"type": "number", "exclusiveMinimum": 0, "maximum": 0.5}}}

    def cost(self, ctx):
        return 10.0

    def plan(self, ctx):
        """(DrivePlan, object xy in map) from the memory, the estimate and the arm's tf; no motion."""
        m = self.member
        path = ctx.params["object"]
        pos = ctx.memory.get(path + "/position", None)
        if not isinstance(pos, dict) or len(pos.get("xyz") or []) != 3 or \
                not all(isinstance(v, (int, float)) and math.isfinite(v) for v in pos["xyz"]):
            raise RatsError(ErrorCode.MISSING_PARAM, "%s drive_to_object: no position of %s in memory (%r)"
                            % (m.id, path, pos))
        size = ctx.memory.get(path + "/size", None)
        driver = m.require_base()
        local = getattr(m.io, "local_frame", "arm_link_0")
        frame = pos.get("frame", "map")
        try:
            arm = m.lookup("map", local)
            xyz = np.append(np.asarray(pos["xyz"], float), 1.0)
            if frame != "map":
                xyz = m.lookup("map", frame) @ xyz
        except Exception as e:  # noqa: BLE001 - tf errors of any kind
            raise RatsError(ErrorCode.PRECONDITION, "%s drive_to_object: no tf map -> %s / %s: %s" % (m.id, local, frame, e))
        size = [float(v) for v in size] if isinstance(size, list) and len(size) == 3 else None
        try:
            plan = D.plan_drive(m.lab_map, m.localizer.pose(), arm, xyz[:2], size, m.pickup_config["pickup_spot"],
                                m.drive_config, driver.cfg["footprint_margin"], driver.cfg["path_step"])
        except D.DriveError as e:
            raise RatsError(ErrorCode.UNREACHABLE, "%s drive_to_object: %s" % (m.id, e.message))
        return plan

    def execute(self, ctx):
        m = self.member
        plan = self.plan(ctx)
        ctx.feedback(0.0, "to (%.3f, %.3f) via %d leg(s), object at spot %s" % (plan.target + (len(plan.legs), plan.spot)))
        out, eta, moves, dist, t = {}, [0.0, 0.0], 0, 0.0, 0.0
        for i, (x, y) in enumerate(plan.legs):
            goal = {"x": x, "y": y, "accept": float(m.drive_config["accept"])}
            if "tolerance" in ctx.params:
                goal["tolerance"] = ctx.params["tolerance"]
                goal["accept"] = max(goal["accept"], float(ctx.params["tolerance"]))
            out = m.run_local("move_base", goal, ctx)
            if not out.get("reached", True):
                m.log.warn("%s drive_to_object: leg %d ended %.3f m from (%.3f, %.3f) (within %.3f m: driven; "
                           "the pickup measures the object)" % (m.id, i + 1, out["distance"], x, y, goal["accept"]))
            eta = [eta[0] + out["odom_error"][0], eta[1] + out["odom_error"][1]]
            moves, dist, t = moves + out["moves"], dist + out["distance"], t + out["time"]
        out = dict(out, odom_error=[_r(eta[0]), _r(eta[1])], moves=moves, distance=_r(dist), time=round(t, 3),
                   target=[_r(v) for v in plan.target], legs=[[_r(a), _r(b)] for a, b in plan.legs],
                   spot=list(plan.spot), object_xy=[_r(v) for v in plan.object_xy])
        return out


def base_matrix(x, y, yaw):
    """4x4 of a base pose on the floor (x, y m, yaw rad)."""
    return transform_matrix((x, y, 0.0), yaw_quat(yaw))


class RoseMember(ArmMember):
    """Rose: the arm actions of :class:`ArmMember` plus ``move_base`` and ``loc``.

    ``base_io`` / ``localizer`` / ``lab_map`` are injected for tests; on ROS ``start``
    (:func:`rats_youbot.ros_io.base.start_rose`) builds them from the ~params."""

    mobile = True

    def __init__(self, member_id="rose", io=None, start=None, config=None, watcher=None, gripper=None,
                 base_io=None, localizer=None, lab_map=None, base_config=None, closed_loop=None, base_frame=None):
        super().__init__(member_id, io=io, start=start, config=config, watcher=watcher, gripper=gripper)
        self.base_io = base_io
        self.localizer = localizer
        self.lab_map = lab_map
        self.base_config = dict(B.BASE_DEFAULTS, **(base_config or {}))
        self.closed_loop = closed_loop
        self.base_frame = base_frame      # her base's tf frame: map poses compose the localizer with it
        self._driver = None
        # drive_to_object's settings (rats_youbot.drive_target.DRIVE_DEFAULTS): config keys drive_<key> or ~params
        self.drive_config = {k: (config or {}).get("drive_" + k, v) for k, v in D.DRIVE_DEFAULTS.items()}
        for cls in (MoveBase, Loc, DriveToObject):
            self.add_action(cls(self))

    def lookup(self, target, source, timeout=2.0):
        """A transform into (or out of) the map: her localizer's base pose now, composed with tf's
        ``base_frame`` <- ``source`` (the arm's mount, robot_state_publisher's); any other: tf's.
        Not tf's own map -> odom: it is future-dated by the transform tolerance, so a lookup at the
        latest common time right after a correction interpolates the old and the new one (the
        thesis' one-shot laser correction moved the estimate up to 17 cm that tf gave late)."""
        mp = self.lab_map.frame if self.lab_map is not None else None
        if self.localizer is None or self.base_frame is None or mp is None or (target == mp) == (source == mp):
            return super().lookup(target, source, timeout)
        if source == mp:
            return np.linalg.inv(self.lookup(source, target, timeout))
        mount = np.eye(4) if source == self.base_frame else super().lookup(self.base_frame, source, timeout)
        return base_matrix(*self.localizer.pose()) @ mount

    @property
    def base_accept(self):
        """pickup's base correction takes a drive as driven as drive_to_object's legs do (``~drive_accept``)."""
        return self.drive_config["accept"]

    def require_base(self):
        if self.base_io is None or self.localizer is None or self.lab_map is None:
            raise RatsError(ErrorCode.HARDWARE, "%s: the base is not set up (no base I/O or localization)" % self.id)
        if self._driver is None:
            # the thesis pipeline's localization comes with the thesis' drive (6.5 describes them as one)
            thesis = self.localizer.source == "thesis"
            closed = not thesis if self.closed_loop is None else self.closed_loop
            self._driver = B.BaseDriver(self.base_io, self.localizer, self.lab_map, self.base_config, closed, thesis)
        return self._driver

    def pose_dict(self):
        if self.localizer is None:
            return {}
        x, y, yaw = self.localizer.pose()
        cov = self.localizer.covariance()
        return {"x": _r(x), "y": _r(y), "yaw": _r(yaw), "frame": self.lab_map.frame if self.lab_map else "map",
                "source": self.localizer.source,
                "covariance": [[float("%.3g" % v) for v in row] for row in cov]}

    def store_pose(self, ctx):
        try:
            ctx.memory.set(POSE_MEMORY_PATH % self.id, self.pose_dict())
        except Exception as e:      # the memory is a convenience here; the result carries the pose
            self.log.info("%s: could not store the pose in memory: %s" % (self.id, e))

    def safe_state(self):
        """Base moving → stop (SPEC §10), then the arm's safe state."""
        if self.base_io is not None:
            try:
                self.base_io.send(0.0, 0.0, 0.0)
            except Exception as e:
                self.log.error("%s: could not stop the base: %s" % (self.id, e))
        super().safe_state()
