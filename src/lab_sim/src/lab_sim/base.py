"""Rose's kinematic mecanum base: the slip/odometry noise model and planar pose helpers (no ROS,
no pybullet).

SPEC §9: the TRUE motion deviates from the commanded one while odometry is what the thesis used,
commanded velocity × time. Along base x the robot falls 3–8 % short; along base y the deviation
is several times larger and grows with the distance travelled and the speed (y under-reported by
~15–30 % on long moves); a small random yaw drift (≤ 1°/m); an abrupt stop (a short slide).
All random draws come from the rng passed in (seeded by the bridge / reset service).
"""
import math

import numpy as np

EPS_V = 1e-9


def wrap_angle(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def integrate_planar(pose, twist, dt):
    """Advance pose (x, y, yaw) by a body-frame twist (vx, vy, wz) over dt (exact for constant
    twist over the step using the mid-point heading)."""
    x, y, yaw = pose
    vx, vy, wz = twist
    mid = yaw + 0.5 * wz * dt
    c, s = math.cos(mid), math.sin(mid)
    return (x + (c * vx - s * vy) * dt, y + (s * vx + c * vy) * dt, wrap_angle(yaw + wz * dt))


class BaseNoise:
    """Turns a commanded body twist into the true one. One *episode* = from the first non-zero
    command after standstill to the next zero command; the per-episode factors are drawn at its
    start. With enabled=False the true twist equals the command."""

    def __init__(self, cfg, rng, enabled=True):
        self.cfg = dict(cfg or {})
        self.rng = rng
        self.enabled = bool(enabled)
        self._moving = False
        self._x_short = 0.0
        self._y_scale = 1.0
        self._yaw_per_m = 0.0
        self._dist_y = 0.0
        self._last_true = (0.0, 0.0, 0.0)

    def reset(self, rng=None):
        if rng is not None:
            self.rng = rng
        self._moving = False
        self._dist_y = 0.0
        self._last_true = (0.0, 0.0, 0.0)

    def _start_episode(self):
        c = self.cfg
        lo, hi = c.get("x_short", [0.03, 0.08])
        self._x_short = float(self.rng.uniform(lo, hi))
        lo, hi = c.get("y_scale", [0.8, 1.2])
        self._y_scale = float(self.rng.uniform(lo, hi))
        ypm = math.radians(float(c.get("yaw_per_m_deg", 0.8)))
        self._yaw_per_m = float(self.rng.uniform(-ypm, ypm))
        self._dist_y = 0.0

    def y_gain(self, dist_y, speed_y, scale=None):
        """Relative excess of the true y motion over the command (before the sign)."""
        c = self.cfg
        g = (float(c.get("y_base", 0.06)) + float(c.get("y_per_m", 0.12)) * dist_y
             + float(c.get("y_per_mps", 0.25)) * abs(speed_y))
        g = min(g, float(c.get("y_max", 0.35)))
        return g * (self._y_scale if scale is None else scale)

    def true_twist(self, cmd, dt):
        """(vx, vy, wz) true body twist for this step given the commanded one."""
        vx, vy, wz = cmd
        moving = abs(vx) > EPS_V or abs(vy) > EPS_V or abs(wz) > EPS_V
        if not self.enabled:
            self._moving = moving
            self._last_true = tuple(cmd)
            return tuple(cmd)
        if moving and not self._moving:
            self._start_episode()
        self._moving = moving
        if not moving:
            self._last_true = (0.0, 0.0, 0.0)
            return (0.0, 0.0, 0.0)
        tvx = vx * (1.0 - self._x_short)
        gain = self.y_gain(self._dist_y, vy)
        tvy = vy * (1.0 + float(self.cfg.get("y_sign", 1.0)) * gain)
        self._dist_y += abs(vy) * dt
        speed = math.hypot(tvx, tvy)
        twz = wz + self._yaw_per_m * speed
        self._last_true = (tvx, tvy, twz)
        return self._last_true

    def stop_slide(self):
        """Body-frame (dx, dy) the base slides on when the command drops to zero (abrupt stop);
        call once at the stop, before the next true_twist."""
        if not self.enabled:
            return (0.0, 0.0)
        tau = float(self.rng.uniform(0.0, float(self.cfg.get("stop_slip_s", 0.03))))
        return (self._last_true[0] * tau, self._last_true[1] * tau)


def expected_y_band(cfg, distance, speed, dt=0.004):
    """(lo, hi) of the relative y excess (true/commanded - 1) of one constant-speed straight y
    move of `distance` at `speed`, over the configured per-episode scale range, including the
    stop slide. For tests: the measured excess must lie inside."""
    noise = BaseNoise(cfg, np.random.default_rng(0))
    out = []
    scales = cfg.get("y_scale", [0.8, 1.2])
    for scale, slide in ((scales[0], 0.0), (scales[1], float(cfg.get("stop_slip_s", 0.03)))):
        d_cmd = d_true = 0.0
        v = speed
        n = int(round(distance / (speed * dt)))
        for _ in range(n):
            g = noise.y_gain(d_cmd, v, scale=scale)
            d_true += v * (1.0 + float(cfg.get("y_sign", 1.0)) * g) * dt
            d_cmd += v * dt
        d_true += v * (1.0 + float(cfg.get("y_sign", 1.0)) * noise.y_gain(d_cmd, v, scale=scale)) * slide
        out.append(d_true / d_cmd - 1.0)
    return min(out), max(out)


class Odometry:
    """Dead reckoning as the thesis used it: commanded velocity × time, in the odom frame (the
    base pose at start / reset is the odom origin)."""

    def __init__(self):
        self.pose = (0.0, 0.0, 0.0)
        self.twist = (0.0, 0.0, 0.0)

    def reset(self):
        self.pose = (0.0, 0.0, 0.0)
        self.twist = (0.0, 0.0, 0.0)

    def update(self, cmd, dt):
        self.twist = tuple(cmd)
        self.pose = integrate_planar(self.pose, cmd, dt)
        return self.pose


# youBot mecanum inverse kinematics for base/joint_states (wheel angular velocities, rad/s)
WHEEL_NAMES = ["wheel_joint_fl", "wheel_joint_fr", "wheel_joint_bl", "wheel_joint_br"]


def wheel_velocities(twist, radius=0.0475, half_x=0.235, half_y=0.15):
    vx, vy, wz = twist
    k = half_x + half_y
    return [(vx - vy - k * wz) / radius, (vx + vy + k * wz) / radius,
            (vx + vy - k * wz) / radius, (vx - vy + k * wz) / radius]
