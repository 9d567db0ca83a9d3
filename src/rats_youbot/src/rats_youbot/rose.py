"""The member ``rose``: Rose's arm (:class:`rats_youbot.member.ArmMember`) plus her base.

| id | params | result |
|---|---|---|
| ``move_base`` | ``{x, y}`` (map, m), ``tolerance`` (0.02 m), ``max_moves`` (5) | ``{x, y, yaw, moves, odom_error: [dx, dy], distance, time, source}`` |
| ``loc`` | {} | ``{x, y, yaw, frame: "map", source, covariance (3×3: x, y, yaw)}`` |

``move_base`` drives without rotating (:mod:`rats_youbot.base`) on the estimate of
:mod:`rats_youbot.localization` (``~localization``: ``fused`` | ``thesis``); ``odom_error`` is
the thesis' η, odometry minus the final estimate. A target that is not finite → SCHEMA; outside
the room minus Rose's footprint, into an obstacle (the table) or not reachable in a straight
line → UNREACHABLE; nothing moves then. Cancel stops the base at once (ABORTED_BY_CORE). Each
drive is announced first (``before_motion(ctx, "base")``, the signal light). Both actions write
the estimate to the memory at ``robots/<id>/pose``.

The base talks through an injected ``base_io`` (``send``, ``odom``, ``clock``) and a localizer
(:func:`rats_youbot.localization.make_localizer`): :class:`rats_youbot.ros_io.RosBaseIO` on ROS,
:class:`rats_youbot.base_testing.FakeBase` in unit tests.
"""
import math

from rats import Action, RatsError
from rats_msgs.error_codes import ErrorCode

from rats_youbot import base as B
from rats_youbot.member import ArmMember, EMPTY_SCHEMA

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
                             "max_moves": {"type": "integer", "minimum": 1, "maximum": 20}}}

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
        cfg = m.base_config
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
                                  before_drive=lambda n: m.before_motion(ctx, "base"))
            except B.BaseError as e:
                driver.stop()
                raise RatsError(_BASE_CODES.get(e.reason, ErrorCode.HARDWARE), "%s: %s" % (m.id, e.message),
                                params=m.pose_dict())
            except BaseException:
                driver.stop()
                raise
            out = {"x": _r(res.x), "y": _r(res.y), "yaw": _r(res.yaw), "moves": res.moves,
                   "odom_error": [_r(res.odom_error[0]), _r(res.odom_error[1])],
                   "distance": _r(res.distance), "time": round(res.elapsed, 3), "source": m.localizer.source}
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


class RoseMember(ArmMember):
    """Rose: the arm actions of :class:`ArmMember` plus ``move_base`` and ``loc``.

    ``base_io`` / ``localizer`` / ``lab_map`` are injected for tests; with ``ros=True``
    :meth:`on_start` builds them from the ~params (:func:`rats_youbot.ros_io.read_base_params`)."""

    def __init__(self, member_id="rose", io=None, ros=False, config=None, watcher=None, gripper=None,
                 base_io=None, localizer=None, lab_map=None, base_config=None, closed_loop=None):
        super().__init__(member_id, io=io, ros=ros, config=config, watcher=watcher, gripper=gripper)
        self.base_io = base_io
        self.localizer = localizer
        self.lab_map = lab_map
        self.base_config = dict(B.BASE_DEFAULTS, **(base_config or {}))
        self.closed_loop = closed_loop
        self._driver = None
        for cls in (MoveBase, Loc):
            self.add_action(cls(self))

    def on_start(self):
        super().on_start()
        if not self.ros:
            return
        import rospy
        from rats_youbot.ros_io import RosBaseIO, read_base_params
        p = read_base_params(rospy, self.robot)
        self.base_config.update(p["base"])
        self.lab_map, self.localizer = p["lab_map"], p["localizer"]
        self.base_io = RosBaseIO(self.robot, self.localizer, **p["io"])
        rospy.loginfo("%s: base of /%s, localization %s, map %s (%s)", self.id, self.robot, self.localizer.source,
                      p["map_file"], ", ".join("%s=%s" % kv for kv in sorted(p["io"].items())))

    def require_base(self):
        if self.base_io is None or self.localizer is None or self.lab_map is None:
            raise RatsError(ErrorCode.HARDWARE, "%s: the base is not set up (no base I/O or localization)" % self.id)
        if self._driver is None:
            closed = self.localizer.source != "thesis" if self.closed_loop is None else self.closed_loop
            self._driver = B.BaseDriver(self.base_io, self.localizer, self.lab_map, self.base_config, closed)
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
