"""Rose's kinematic mecanum base: the slip/odometry noise model and planar pose helpers (no ROS,
no pybullet).

SPEC §9 and the thesis (chapter 5.3.3, table 4): the TRUE motion deviates from the commanded one
while odometry is what the thesis used, commanded velocity × time. The model, per motion
*episode* (from the first non-zero command after standstill to the next zero command):

- start-up: the controller starts late (``start_delay_s``, the command is sent asynchronously)
  and the wheels first spin on the smooth, dusty floor (``start_slip_s`` at ``start_traction``);
- acceleration limit (``accel``, m/s²) on speeding up; the stop is abrupt (the controller sets the
  speed to zero at once) with a short slide (``stop_slip_s``);
- the platform's minimum speed (``min_speed``, 0.01 m/s): a slower axis command does not turn
  the wheels (odometry still counts it);
- along base x the robot falls ``x_short`` short; along base y the true motion exceeds the
  command by a gain that grows with the distance travelled and the speed;
- combined x+y moves couple: while both axes move, the rollers slip on the diagonal (the x speed
  loses ``xy_x_slip`` of itself), the x speed gains ``xy_coupling`` × the y travel so far × |v_y|
  (the rollers' side slip pushes forward) and y gains ``xy_y_gain`` more; the thesis' combined
  classes (table 4) disagree on the sign of the x effect (see the README), these two terms are
  the pair that keeps all four within x1.5 of its medians;
- a small random yaw drift (≤ 1°/m).

All random draws come from the rng passed in (seeded by the bridge / reset service); ``draws``
pins them (for bands in tests). ``simulate_drive`` runs the model without pybullet and
``thesis_schedule`` is the thesis' way to drive (per-axis speed from the distance, t = d / v).
"""
import math

import numpy as np

EPS_V = 1e-9

# defaults of lab.yaml noise.base (every key optional); ranges are [lo, hi] drawn per episode
BASE_DEFAULTS = {
    "x_short": [0.03, 0.08],       # fraction of the commanded x travel the robot falls short
    "y_base": 0.2,                 # y gain = y_base + y_per_m * d_y + y_per_mps * |v_y| ...
    "y_per_m": 0.1,
    "y_per_mps": 0.25,
    "y_max": 0.45,                 # ... capped, times a per-episode factor in y_scale
    "y_scale": [0.8, 1.2],
    "y_sign": 1.0,                 # +1: true y > commanded (odometry under-reports y)
    "yaw_per_m_deg": 0.8,          # yaw drift per metre, drawn in [-v, v]
    "stop_slip_s": 0.03,           # s, slide on at the stop: up to this × speed
    "start_delay_s": [0.05, 0.15],  # s, no motion after the first command of an episode
    "start_slip_s": [0.05, 0.25],  # s, then the wheels spin ...
    "start_traction": 0.5,         # ... moving the base at this fraction of the speed
    "accel": 0.8,                  # m/s², speeding up (the stop is abrupt)
    "min_speed": 0.01,             # m/s per axis; slower commands do not turn the wheels
    "xy_coupling": 0.25,           # 1/m: x gains this × y travel × |v_y| while both move
    "xy_y_gain": 0.02,             # extra relative y gain while both axes move
    "xy_x_slip": 0.05,             # fraction of the x speed lost while both axes move (diagonal slip)
}
_RANGES = ("x_short", "y_scale", "start_delay_s", "start_slip_s")


def base_config(cfg):
    """lab.yaml noise.base merged with BASE_DEFAULTS; unknown keys or bad ranges -> ValueError."""
    cfg = dict(cfg or {})
    unknown = set(cfg) - set(BASE_DEFAULTS)
    if unknown:
        raise ValueError("noise.base: unknown keys %s (known: %s)" % (sorted(unknown), sorted(BASE_DEFAULTS)))
    out = dict(BASE_DEFAULTS, **cfg)
    for key in _RANGES:
        lo, hi = [float(v) for v in out[key]]
        if not lo <= hi:
            raise ValueError("noise.base.%s must be [lo, hi] with lo <= hi, got %r" % (key, out[key]))
        out[key] = [lo, hi]
    for key in BASE_DEFAULTS:
        if key not in _RANGES:
            out[key] = float(out[key])
    if out["accel"] <= 0 or out["min_speed"] < 0 or not 0 <= out["start_traction"] <= 1:
        raise ValueError("noise.base: need accel > 0, min_speed >= 0, 0 <= start_traction <= 1")
    return out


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
    """Turns a commanded body twist into the true one (see the module doc). With enabled=False
    the true twist equals the command. ``draws`` (dict) pins per-episode draws by key
    (x_short, y_scale, yaw_per_m (rad/m), start_delay_s, start_slip_s, stop_slip_s)."""

    def __init__(self, cfg, rng, enabled=True, draws=None):
        self.cfg = base_config(cfg)
        self.rng = rng
        self.enabled = bool(enabled)
        self.draws = dict(draws or {})
        self._moving = False
        self._d = {}
        self._t = 0.0
        self._v = (0.0, 0.0)
        self._dist_y = 0.0
        self._last_true = (0.0, 0.0, 0.0)

    @property
    def moving(self):
        return self._moving

    def reset(self, rng=None):
        if rng is not None:
            self.rng = rng
        self._moving = False
        self._dist_y = 0.0
        self._t = 0.0
        self._v = (0.0, 0.0)
        self._last_true = (0.0, 0.0, 0.0)

    def _draw(self, key, lo, hi):
        return float(self.draws[key]) if key in self.draws else float(self.rng.uniform(lo, hi))

    def _start_episode(self):
        c = self.cfg
        ypm = math.radians(c["yaw_per_m_deg"])
        # draw order fixed (reproducible per seed)
        self._d = {"x_short": self._draw("x_short", *c["x_short"]),
                   "y_scale": self._draw("y_scale", *c["y_scale"]),
                   "yaw_per_m": self._draw("yaw_per_m", -ypm, ypm),
                   "start_delay_s": self._draw("start_delay_s", *c["start_delay_s"]),
                   "start_slip_s": self._draw("start_slip_s", *c["start_slip_s"])}
        self._dist_y = 0.0
        self._t = 0.0
        self._v = (0.0, 0.0)

    def y_gain(self, dist_y, speed_y, scale=None):
        """Relative excess of the true y motion over the command (before the sign)."""
        c = self.cfg
        g = c["y_base"] + c["y_per_m"] * dist_y + c["y_per_mps"] * abs(speed_y)
        g = min(g, c["y_max"])
        return g * (self._d.get("y_scale", 1.0) if scale is None else scale)

    def _target(self, vx, vy):
        """The steady true (vx, vy) for a command, before start-up and the acceleration limit."""
        c = self.cfg
        vmin = c["min_speed"]
        vx = vx if abs(vx) >= vmin else 0.0
        vy = vy if abs(vy) >= vmin else 0.0
        both = vx != 0.0 and vy != 0.0
        tvx = vx * (1.0 - self._d["x_short"])
        if both:
            tvx *= 1.0 - c["xy_x_slip"]
            tvx = math.copysign(abs(tvx) + c["xy_coupling"] * self._dist_y * abs(vy), vx)
        gain = self.y_gain(self._dist_y, vy) + (c["xy_y_gain"] if both else 0.0)
        tvy = vy * (1.0 + c["y_sign"] * gain)
        return tvx, tvy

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
            self._v = (0.0, 0.0)
            self._last_true = (0.0, 0.0, 0.0)
            return (0.0, 0.0, 0.0)
        c, d = self.cfg, self._d
        tx, ty = self._target(vx, vy)
        self._dist_y += abs(vy) * dt
        t = self._t
        self._t += dt
        if t < d["start_delay_s"]:
            self._v = (0.0, 0.0)
            self._last_true = (0.0, 0.0, 0.0)
            return self._last_true
        if t < d["start_delay_s"] + d["start_slip_s"]:
            tx, ty = tx * c["start_traction"], ty * c["start_traction"]
        # slowing down is immediate (abrupt stop); speeding up is limited to accel
        v = list(self._v)
        step = [0.0, 0.0]
        for i, target in enumerate((tx, ty)):
            if target * v[i] >= 0.0 and abs(target) <= abs(v[i]):
                v[i] = target
            else:
                if target * v[i] < 0.0:
                    v[i] = 0.0
                step[i] = target - v[i]
        norm = math.hypot(*step)
        lim = c["accel"] * dt
        k = 1.0 if norm <= lim else lim / norm
        v = [v[0] + k * step[0], v[1] + k * step[1]]
        self._v = (v[0], v[1])
        speed = math.hypot(v[0], v[1])
        twz = wz + d["yaw_per_m"] * speed
        self._last_true = (v[0], v[1], twz)
        return self._last_true

    def stop_slide(self):
        """Body-frame (dx, dy) the base slides on when the command drops to zero (abrupt stop);
        call once at the stop, before the next true_twist."""
        if not self.enabled:
            return (0.0, 0.0)
        tau = self._draw("stop_slip_s", 0.0, self.cfg["stop_slip_s"])
        return (self._last_true[0] * tau, self._last_true[1] * tau)


def simulate_drive(cfg, rng, schedule, dt=0.004, enabled=True, draws=None, noise=None):
    """Run the model like lab_sim's world does, without pybullet: ``schedule`` = [(twist,
    seconds), ...] then a stop. Returns (true pose, odometry pose), both (x, y, yaw) in the
    start frame. Pass ``noise`` (a BaseNoise) to keep its episode state between calls."""
    noise = noise or BaseNoise(cfg, rng, enabled, draws)
    true, odo = (0.0, 0.0, 0.0), Odometry()
    for twist, seconds in schedule:
        for _ in range(int(round(seconds / dt))):
            true = integrate_planar(true, noise.true_twist(twist, dt), dt)
            odo.update(twist, dt)
    dx, dy = noise.stop_slide()
    noise.true_twist((0.0, 0.0, 0.0), dt)
    c, s = math.cos(true[2]), math.sin(true[2])
    return (true[0] + c * dx - s * dy, true[1] + s * dx + c * dy, true[2]), odo.pose


# The thesis (6.5) picks each axis' speed by its distance ("Fallunterscheidung"), low for
# accuracy but never below the platform's 0.01 m/s; it gives no figures, so these are ours:
# (up to distance m, speed m/s)
THESIS_SPEEDS = ((0.1, 0.05), (0.5, 0.1), (float("inf"), 0.12))


def thesis_speed(distance, table=THESIS_SPEEDS, min_speed=0.01):
    for upto, speed in table:
        if distance <= upto:
            return max(speed, min_speed)
    return max(table[-1][1], min_speed)


def thesis_schedule(dx, dy, table=THESIS_SPEEDS, min_speed=0.01):
    """[(twist, seconds), ...] for a base-frame move (dx, dy) the thesis' way: per-axis speed
    from the distance, each axis driven for t = d / v, both at once (the shorter one stops first)."""
    legs = []
    vx = math.copysign(thesis_speed(abs(dx), table, min_speed), dx) if abs(dx) > 0 else 0.0
    vy = math.copysign(thesis_speed(abs(dy), table, min_speed), dy) if abs(dy) > 0 else 0.0
    tx = abs(dx / vx) if vx else 0.0
    ty = abs(dy / vy) if vy else 0.0
    t_both = min(tx, ty) if vx and vy else 0.0
    if t_both > 0:
        legs.append(((vx, vy, 0.0), t_both))
    if tx > t_both:
        legs.append(((vx, 0.0, 0.0), tx - t_both))
    if ty > t_both:
        legs.append(((0.0, vy, 0.0), ty - t_both))
    return legs


def eta(true, odo, dx, dy):
    """The thesis' η per axis (m): odometry minus position along the commanded direction of each
    axis (η_x > 0: odometry ahead; η_y < 0: odometry short), base frame of the start."""
    sx = math.copysign(1.0, dx) if dx else 1.0
    sy = math.copysign(1.0, dy) if dy else 1.0
    return (odo[0] - true[0]) * sx, (odo[1] - true[1]) * sy


def expected_band(cfg, schedule, axis, dt=0.004):
    """(lo, hi) of the true travel along ``axis`` (0 = x, 1 = y; start frame, m) that the model
    allows for ``schedule``: the extremes over the corners of the per-episode draw ranges (the
    travel is monotonic in each draw). For tests: a measured travel must lie inside."""
    c = base_config(cfg)
    vals = []
    for xs in c["x_short"]:
        for ys in c["y_scale"]:
            for sd in c["start_delay_s"]:
                for ss in c["start_slip_s"]:
                    for slide in (0.0, c["stop_slip_s"]):
                        draws = {"x_short": xs, "y_scale": ys, "yaw_per_m": 0.0,
                                 "start_delay_s": sd, "start_slip_s": ss, "stop_slip_s": slide}
                        true, _ = simulate_drive(c, None, schedule, dt, draws=draws)
                        vals.append(true[axis])
    return min(vals), max(vals)


def expected_y_band(cfg, distance, speed, dt=0.004):
    """(lo, hi) of the relative y excess (true/commanded - 1) of one constant-speed straight y
    move of ``distance`` at ``speed`` (see expected_band)."""
    lo, hi = expected_band(cfg, [((0.0, speed, 0.0), distance / speed)], 1, dt)
    return lo / distance - 1.0, hi / distance - 1.0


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
