"""Rose's base motion (no ROS; I/O injected): drive to a map point without rotating, as the
thesis does (6.5), on the localization's estimate.

    driver = BaseDriver(io, localizer, lab_map, config)
    driver.check_target(x, y)                       # BaseError(UNREACHABLE / SCHEMA), nothing moves
    res = driver.move((x, y), tolerance=0.02, max_moves=5, cancel=fn, progress=fn, before_drive=fn)

``io``: ``send(vx, vy, wz)`` (base-frame m/s, rad/s: ``cmd_vel``), ``odom()`` → (pose, twist,
wall time of receipt) or None, ``clock`` (``now()`` motion time, ``wall()``, ``sleep(s)``).
The localizer is one of :mod:`rats_youbot.localization` (``pose()``, ``scans``,
``after_move(target)``, ``odom_pose_in_map``).

One *move* = one drive phase: the per-axis speed comes from the remaining distance along that
base axis (``gain`` × distance, at most ``v_max``, never below the platform's ``v_min`` =
0.01 m/s); the base-frame velocities come from the map displacement and the estimated yaw.
``closed_loop`` (the fused estimator) re-plans every ``control_period`` from the estimate and
stops an axis once it is within ``axis_done`` (again beyond ``axis_restart``); open loop drives each axis for
t = distance / speed. Then stop, wait until the base is still and ``settle_scans`` scans have
come in, take the estimate, and move again while farther than ``aim`` × ``tolerance``
(≤ ``max_moves``); it fails when the last estimate is still farther than ``tolerance``.

``thesis=True`` (the thesis pipeline) is the thesis' drive (6.5) and nothing of ours: each axis'
speed by a case distinction on its distance (``thesis_speed_upto`` / ``thesis_speeds``, the table
lab_sim's slip is calibrated at), driven open loop for t = r / v and stopped at once (5.3.3: the
platform "setzt die Geschwindigkeit direkt auf null"), one drive per move, then the localization's
update; no tolerance, no second move, no slower drive while holding - whatever pose is reached is
the result (the pickup's Eye corrections and the negotiation take it from there).
"""
import math
from collections import namedtuple

from ros_helpers import params

from rats_youbot.localization import between, compose

BASE_DEFAULTS = params.declared("rats_youbot", "rose", namespace="base/")   # config/rose.yaml base: (~base/<key>), units

MoveResult = namedtuple("MoveResult", "x y yaw moves odom_error reached distance elapsed")


class BaseError(Exception):
    """A base failure: ``reason`` one of UNREACHABLE, SCHEMA, CANCELED, TIMEOUT, HARDWARE."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason
        self.message = message


def axis_speed(distance, cfg):
    """Speed (m/s, ≥ 0) for an axis with ``distance`` m to go: gain × d within [v_min, v_max]."""
    d = abs(float(distance))
    if d <= 0.0:
        return 0.0
    return min(cfg["v_max"], max(cfg["v_min"], cfg["gain"] * d))


def base_frame(dx, dy, yaw):
    """Map displacement → base-frame displacement at heading yaw."""
    c, s = math.cos(yaw), math.sin(yaw)
    return c * dx + s * dy, -s * dx + c * dy


def holding_config(cfg):
    """The drive settings while the gripper holds something: ``v_max`` at most ``holding_v_max``,
    ``accel`` = ``holding_accel`` (m/s², per axis; 0 = unlimited)."""
    out = dict(cfg)
    out["v_max"] = min(float(cfg["v_max"]), float(cfg["holding_v_max"]))
    out["accel"] = float(cfg["holding_accel"])
    return out


def ramp(v_now, v_want, accel, dt):
    """``v_want`` reached from ``v_now`` at most ``accel`` × ``dt`` per axis (accel 0 = at once)."""
    if not accel or accel <= 0:
        return list(v_want)
    dv = accel * max(0.0, dt)
    return [vn + max(-dv, min(dv, vw - vn)) for vn, vw in zip(v_now, v_want)]


def thesis_axis_speed(distance, cfg):
    """The thesis' speed (m/s, ≥ 0) for an axis with ``distance`` m to go (6.5's case distinction,
    never below the platform's v_min)."""
    d = abs(float(distance))
    if d <= 0.0:
        return 0.0
    speeds = list(cfg["thesis_speeds"])
    for upto, v in zip(cfg["thesis_speed_upto"], speeds):
        if d <= upto:
            return max(float(v), cfg["v_min"])
    return max(float(speeds[-1]), cfg["v_min"])


def thesis_profile(d, cfg):
    """(speed m/s signed, cut time s, end time s) of one axis' drive the thesis' way (6.5: "aus r
    und v [wird] die Zeit t ermittelt ... Nach Ablauf der Zeit t wird die Plattform gestoppt")."""
    v = thesis_axis_speed(d, cfg)
    if v <= 0.0:
        return 0.0, 0.0, 0.0
    t = abs(d) / v
    return math.copysign(v, d), t, t


def open_loop_profile(d, cfg):
    """(speed m/s signed, cut time s, end time s) of one axis' open-loop drive of ``d`` m: full speed
    until the cut, then (with ``accel``) the ramp down ends at the end time; the ramps up and down
    together lose v²/a, so the cut is d / v and the speed is lowered to √(d·a) when d < v²/a."""
    if abs(d) <= 0:
        return 0.0, 0.0, 0.0
    v = axis_speed(d, cfg)
    a = float(cfg.get("accel") or 0.0)
    if a <= 0:
        t = abs(d) / v
        return math.copysign(v, d), t, t
    v = min(v, math.sqrt(abs(d) * a))
    t = abs(d) / v
    return math.copysign(v, d), t, t + v / a


def planned_time(bx, by, cfg):
    """Motion time (s) of one drive of (bx, by) m along the base axes at the per-axis speeds
    (each axis slows down proportionally towards its target, never below v_min; with ``accel``
    plus the ramp up to v_max)."""
    a = float(cfg.get("accel") or 0.0)
    t_ramp = float(cfg["v_max"]) / a if a > 0 else 0.0
    t = 0.0
    for d in (abs(bx), abs(by)):
        if d <= cfg["axis_done"]:
            continue
        v0 = axis_speed(d, cfg)
        d_slow = cfg["v_max"] / cfg["gain"]
        cruise = max(0.0, d - d_slow) / cfg["v_max"]
        d_min = cfg["v_min"] / cfg["gain"]
        slow = math.log(max(min(d, d_slow), d_min) / d_min) / cfg["gain"] + d_min / cfg["v_min"]
        t = max(t, t_ramp + (cruise + slow if v0 >= cfg["v_min"] else d / cfg["v_min"]))
    return t


class BaseDriver:
    def __init__(self, io, localizer, lab_map, config=None, closed_loop=True, thesis=False):
        self.io = io
        self.loc = localizer
        self.map = lab_map
        self.cfg = dict(BASE_DEFAULTS, **(config or {}))
        self.thesis = bool(thesis)
        self.closed_loop = bool(closed_loop) and not self.thesis
        self._odom_seen = None      # (wall stamp of the newest odometry, motion clock when first seen)

    # -- checks --------------------------------------------------------------------------------
    def check_target(self, x, y, start=None):
        """BaseError(SCHEMA) for a non-finite target, (UNREACHABLE) for one Rose's footprint
        cannot occupy or reach in a straight line from ``start`` (default: the estimate)."""
        if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in (x, y)):
            raise BaseError("SCHEMA", "move_base: target (%s, %s) must be finite numbers (m in %s)"
                            % (x, y, self.map.frame))
        p = start if start is not None else self.loc.pose()
        why = self.map.check_pose(x, y, p[2], None, self.cfg["footprint_margin"])
        if why is None:
            why = self.map.check_path(p[:2], (x, y), p[2], None, self.cfg["footprint_margin"], self.cfg["path_step"])
        if why is not None:
            raise BaseError("UNREACHABLE", "move_base (%.3f, %.3f): %s" % (x, y, why))

    def stop(self):
        self.io.send(0.0, 0.0, 0.0)

    # -- motion --------------------------------------------------------------------------------
    def move(self, target, tolerance=None, max_moves=None, cancel=None, progress=None, before_drive=None,
             gentle=False, accept=None):
        """Drive to ``target`` (x, y) in the map; MoveResult, BaseError on failure (the base is
        stopped before it raises). ``gentle``: the gripper holds something — slower and with
        ramped velocity changes (:func:`holding_config`). ``accept`` (m, >= tolerance): after
        ``max_moves`` an estimate this close to the target is a result (``reached`` False), not
        UNREACHABLE."""
        # the thesis (6.5) drives the same way whether or not the gripper holds something
        cfg = holding_config(self.cfg) if gentle and not self.thesis else self.cfg
        tol = cfg["tolerance"] if tolerance is None else float(tolerance)
        n_max = cfg["max_moves"] if max_moves is None else int(max_moves)
        if self.thesis:
            n_max = 1               # 6.5: one drive, then the position update - no second move
        tx, ty = float(target[0]), float(target[1])
        self.check_target(tx, ty)
        clock = self.io.clock
        t0 = clock.now()
        start = self.loc.pose()
        o_start = self._odom_pose()
        d0 = math.hypot(tx - start[0], ty - start[1])
        moves = 0
        reached = d0 <= tol
        good = d0 <= 0.0 if self.thesis else d0 <= cfg["aim"] * tol
        while not good and moves < n_max:
            p = self.loc.pose()
            self.check_target(tx, ty, start=p)
            if before_drive is not None:
                before_drive(moves)
            moves += 1
            try:
                self._drive((tx, ty), cancel, progress, d0, moves, cfg)
            finally:
                self.stop()
            self._settle(cancel)
            self.loc.after_move((tx, ty))
            p = self.loc.pose()
            dist = math.hypot(tx - p[0], ty - p[1])
            reached, good = dist <= tol, dist <= cfg["aim"] * tol
        p = self.loc.pose()
        o_end = self._odom_pose()
        # the thesis' η: where odometry alone says the base went, minus the final estimate
        odo = compose(start, between(o_start, o_end)) if o_start is not None and o_end is not None else p
        res = MoveResult(p[0], p[1], p[2], moves, (odo[0] - p[0], odo[1] - p[1]), reached,
                         math.hypot(tx - p[0], ty - p[1]), clock.now() - t0)
        if self.thesis:
            return res              # 6.5: the reached (localized) pose is the result, no tolerance
        if not reached and (accept is None or res.distance > float(accept)):
            raise BaseError("UNREACHABLE", "move_base (%.3f, %.3f): still %.3f m away after %d moves (tolerance %.3f m)"
                            % (tx, ty, res.distance, moves, tol))
        return res

    def _odom_pose(self):
        o = self.io.odom()
        return None if o is None else tuple(o[0])

    def _check_io(self, w_last_clock, t_last):
        """HARDWARE when odometry stops (older than odom_timeout in wall time while the motion
        clock ran on for odom_timeout too: a simulator starved by a loaded machine stops both its
        clock and its odometry, which is slow, not unreachable) or the clock stops for clock_stall."""
        cfg, clock = self.cfg, self.io.clock
        o = self.io.odom()
        now = clock.now()
        if o is not None and (self._odom_seen is None or self._odom_seen[0] != o[2]):
            self._odom_seen = (o[2], now)           # the motion clock when this reading was first seen
        if o is None or (clock.wall() - o[2] > cfg["odom_timeout"] and now - self._odom_seen[1] > cfg["odom_timeout"]):
            raise BaseError("HARDWARE", "move_base: no odometry for %.1f s (%s; driver unreachable?)"
                            % (cfg["odom_timeout"], "none received" if o is None
                               else "the newest is %.2f s old" % (clock.wall() - o[2])))
        if now > t_last:
            return clock.wall(), now
        if clock.wall() - w_last_clock > cfg["clock_stall"]:
            raise BaseError("HARDWARE", "move_base: the clock stopped advancing (simulator dead?)")
        return w_last_clock, t_last

    def _wait_odometry(self, cancel):
        """Before a drive (nothing moves yet): wait up to odom_wait for fresh odometry, so that a
        driver busy for a moment (start-up, load) is not taken for a dead one."""
        cfg, clock = self.cfg, self.io.clock
        w0 = clock.wall()
        while True:
            o = self.io.odom()
            if o is not None and clock.wall() - o[2] <= cfg["odom_timeout"]:
                return
            if cancel is not None and cancel():
                raise BaseError("CANCELED", "move_base canceled; the base is stopped")
            if clock.wall() - w0 > cfg["odom_wait"]:
                return          # _check_io reports it
            clock.sleep(cfg["control_period"])

    def _drive(self, target, cancel, progress, d0, move_no, cfg=None):
        cfg, clock = cfg or self.cfg, self.io.clock
        self._wait_odometry(cancel)
        p = self.loc.pose()
        bx, by = base_frame(target[0] - p[0], target[1] - p[1], p[2])
        # open loop: fixed per-axis speeds and durations from the estimate at the start
        prof = [(thesis_profile if self.thesis else open_loop_profile)(d, cfg) for d in (bx, by)]
        plan_t = planned_time(bx, by, cfg) if self.closed_loop else max(pr[2] for pr in prof)
        timeout = cfg["timeout_factor"] * plan_t + cfg["timeout_margin"]
        wall_bound = cfg["wall_factor"] * timeout + cfg["wall_margin"]
        t_start, w_start = clock.now(), clock.wall()
        w_clock, t_clock = w_start, t_start
        accel = 0.0 if self.thesis else float(cfg.get("accel") or 0.0)    # 5.3.3: the thesis' stop is abrupt
        v_sent, t_sent = [0.0, 0.0], t_start
        done = [abs(bx) <= cfg["axis_done"], abs(by) <= cfg["axis_done"]]
        best, t_best = math.hypot(bx, by), t_start
        while True:
            if cancel is not None and cancel():
                self.stop()
                raise BaseError("CANCELED", "move_base canceled; the base is stopped")
            w_clock, t_clock = self._check_io(w_clock, t_clock)
            now = clock.now()
            el = now - t_start
            p = self.loc.pose()
            rem = math.hypot(target[0] - p[0], target[1] - p[1])
            if progress is not None:
                progress(max(0.0, 1.0 - rem / d0) if d0 > 0 else 1.0, rem, move_no, p)
            if self.closed_loop:
                rx, ry = base_frame(target[0] - p[0], target[1] - p[1], p[2])
                v = []
                for i, r in enumerate((rx, ry)):
                    # hysteresis: an axis stops within axis_done and starts again beyond
                    # axis_restart (the other axis' motion and the yaw drift can push it off)
                    if abs(r) <= cfg["axis_done"]:
                        done[i] = True
                    elif abs(r) > cfg["axis_restart"]:
                        done[i] = False
                    v.append(0.0 if done[i] else math.copysign(axis_speed(r, cfg), r))
            else:
                v = [vi if el < cut else 0.0 for vi, cut, _ in prof]
                done = [el >= end for _, _, end in prof]
            if all(done) and (not accel or not any(v_sent)):
                return
            if el > timeout or clock.wall() - w_start > wall_bound:
                raise BaseError("TIMEOUT", "move_base: drive %d not finished after %.1f s (planned %.1f s)"
                                % (move_no, el, plan_t))
            if rem < best - 0.005:
                best, t_best = rem, now
            elif self.closed_loop and now - t_best > cfg["stall_time"]:
                raise BaseError("HARDWARE", "move_base: no progress for %.1f s at (%.3f, %.3f), %.3f m short "
                                "(blocked? lab_sim reports contacts on /rose/lab_sim/contact)"
                                % (cfg["stall_time"], p[0], p[1], rem))
            if accel:
                v = ramp(v_sent, v, accel, now - t_sent)
                v = [0.0 if abs(x) < 1e-9 else x for x in v]
            v_sent, t_sent = list(v), now
            self.io.send(v[0], v[1], 0.0)
            clock.sleep(cfg["control_period"])

    def _settle(self, cancel):
        """Wait (bounded) until the odometry is still and settle_scans new scans came in."""
        cfg, clock = self.cfg, self.io.clock
        t0, w0 = clock.now(), clock.wall()
        scans0 = None
        while True:
            if cancel is not None and cancel():
                raise BaseError("CANCELED", "move_base canceled; the base is stopped")
            o = self.io.odom()
            still = o is not None and max(abs(v) for v in o[1]) <= cfg["still_speed"]
            if still and scans0 is None:
                scans0 = self.loc.scans
            if scans0 is not None and self.loc.scans - scans0 >= cfg["settle_scans"]:
                return
            if clock.now() - t0 > cfg["settle_timeout"] or clock.wall() - w0 > 3 * cfg["settle_timeout"] + 5:
                if not still:
                    raise BaseError("HARDWARE", "move_base: the base did not come to rest after the stop")
                return      # no laser: the estimate is odometry only
            clock.sleep(cfg["control_period"])
