"""rats_ik — closed-form kinematics of the KUKA youBot arm (SPEC §6), C++ on Orocos KDL.

Poses are 4x4 numpy arrays of the tool point (centre between the fingertip ends; z = approach,
y = finger travel) in the arm base frame ``arm_link_0``; joint vectors are 5 angles (rad) in the
youbot_driver convention (fold = 0). Quick use::

    import rats_ik
    T = rats_ik.fk(rats_ik.CANDLE)                       # candle: tool at (0.033, 0, 0.655)
    q = rats_ik.ik(T, rats_ik.FRONT_ELBOW_UP)            # 5 angles, or None if unreachable
    for config, q in rats_ik.ik_all(T): ...
    qs = rats_ik.plan(q_now, rats_ik.linear_path(T_above, T_grasp))   # 5 mm steps, cheapest chain

Bad input (wrong shape, NaN, a rotation that is not orthonormal) raises ValueError; an
unreachable pose is ``None`` from ``ik`` and an ``UnreachableError`` from ``plan``.
A pose the 5-DOF arm cannot take exactly (approach axis out of the arm plane) is projected onto
the arm plane (minimal rotation, SPEC §6) and the solution is for the projected pose; ``project``
returns that pose.
"""
import collections
import math

import numpy as np

from youbot_lab_description import geometry as _geometry
from youbot_lab_description.geometry import JOINT_NAMES  # arm_joint_1 .. arm_joint_5, the order of every q

from rats_ik import _core

FRONT_ELBOW_UP = "front_elbow_up"
FRONT_ELBOW_DOWN = "front_elbow_down"
BACK_ELBOW_UP = "back_elbow_up"
BACK_ELBOW_DOWN = "back_elbow_down"
CONFIGS = (FRONT_ELBOW_UP, FRONT_ELBOW_DOWN, BACK_ELBOW_UP, BACK_ELBOW_DOWN)
assert CONFIGS == tuple(_core.CONFIG_NAMES)

# Reasons an ik call can fail (ik_status, UnreachableError.reason)
OK = "ok"
OUT_OF_REACH = "out_of_reach"
JOINT_LIMITS = "joint_limits"
UNREACHABLE_ORIENTATION = "unreachable_orientation"
STATUSES = tuple(_core.STATUS_NAMES)

_PARAM_NAMES = ("base_z", "j2_x", "j2_z", "a2", "a3", "d5", "tool_z", "candle", "sign", "lower", "upper",
                "limit_tolerance")

VELOCITY_LIMIT = _geometry.velocity_limit()  # rad/s, every joint (SPEC §2: π/2; youbot_arm.yaml velocity_limit)
# rad: the driver's limits are strict (a setpoint ON a limit is refused, SPEC §10); RATS' own
# targets (FOLD, CANDLE, holds) keep at least this far inside them
LIMIT_MARGIN = 1e-4

def arm_params(geo=None):
    """Keyword arguments for :class:`YoubotArm` from a loaded (or the default) geometry
    (youbot_lab_description's ``config/youbot_arm.yaml``)."""
    geo = geo or _geometry.load()
    j = geo["joints"]
    return {
        "base_z": float(j[0]["xyz"][2]),
        "j2_x": float(j[1]["xyz"][0]),
        "j2_z": float(j[1]["xyz"][2]),
        "a2": float(j[2]["xyz"][2]),
        "a3": float(j[3]["xyz"][2]),
        "d5": float(j[4]["xyz"][2]),
        "tool_z": float(geo["tool"]["xyz"][2]),
        "candle": [float(x["candle"]) for x in j],
        "sign": [float(x["axis"][2 if i in (0, 4) else 1]) for i, x in enumerate(j)],
        "lower": [float(x["lower"]) for x in j],
        "upper": [float(x["upper"]) for x in j],
    }


Plan = collections.namedtuple("Plan", "q configs flipped cost")
Plan.__doc__ = """A plan: q (N, 5) joint vectors, configs (N names), flipped (N bools: solved for the pose
turned by pi about the approach, symmetric_gripper only), cost (sum dq^2 from q_start, rad^2)."""

__all__ = [
    "YoubotArm", "UnreachableError", "fk", "ik", "ik_status", "ik_all", "ik_nearest", "project", "config_of",
    "fk_batch", "ik_batch", "linear_path", "plan", "to_candle_zero", "from_candle_zero", "within_limits",
    "pose", "pose_to_xyzrpy", "pose_error", "flip_gripper", "Plan", "VELOCITY_LIMIT", "CONFIGS", "FRONT_ELBOW_UP", "FRONT_ELBOW_DOWN", "BACK_ELBOW_UP",
    "BACK_ELBOW_DOWN", "CANDLE", "FOLD", "LOWER", "UPPER", "LIMIT_MARGIN", "arm_params", "JOINT_NAMES", "STATUSES", "ik_all_batch",
    "default_arm",
]


class UnreachableError(RuntimeError):
    """A pose of a plan has no solution in any configuration.

    ``index``: the first such pose (0-based); ``reason``: one of STATUSES (``out_of_reach``,
    ``joint_limits``, ``unreachable_orientation``)."""

    def __init__(self, index, reason, pose=None):
        self.index = index
        self.reason = reason
        self.pose = pose
        where = ""
        if pose is not None:
            where = " (target xyz = [%.4f, %.4f, %.4f] m in arm_link_0)" % tuple(pose[:3, 3])
        super().__init__("pose %d is unreachable: %s%s" % (index, _core.status_message(STATUSES.index(reason)), where))


def _config_index(config):
    if isinstance(config, str) and config in CONFIGS:
        return CONFIGS.index(config)
    raise ValueError("config must be one of %s, got %r" % (", ".join(CONFIGS), config))


class YoubotArm:
    """The youBot arm. Defaults = config/youbot_arm.yaml (the driver's joint limits, SPEC §2).

    Keyword overrides (SI units): ``base_z, j2_x, j2_z, a2, a3, d5, tool_z`` (m), ``candle``,
    ``lower``, ``upper`` (5 values each, rad, driver convention), ``sign`` (theta = sign * (q -
    candle)), ``limit_tolerance`` (rad; a solution this close outside a limit is put on it)."""

    def __init__(self, **overrides):
        params = _core.ArmParams()
        for key, value in overrides.items():
            if key not in _PARAM_NAMES:
                raise ValueError("YoubotArm: unknown parameter %r (known: %s)" % (key, ", ".join(_PARAM_NAMES)))
            if key in ("candle", "sign", "lower", "upper"):
                value = np.asarray(value, dtype=float)
                if value.shape != (5,):
                    raise ValueError("YoubotArm: %s must have 5 values, got shape %s" % (key, value.shape))
                value = [float(v) for v in value]
            else:
                value = float(value)
            setattr(params, key, value)
        self._k = _core.Kinematics(params)  # validates (ValueError with the reason)
        p = self._k.params
        self.params = {name: (np.array(getattr(p, name)) if name in ("candle", "sign", "lower", "upper")
                              else getattr(p, name)) for name in _PARAM_NAMES}

    @classmethod
    def from_yaml(cls, path=None, **overrides):
        """An arm built from a geometry file (default: THE config/youbot_arm.yaml)."""
        kw = arm_params(_geometry.load(path))
        kw.update(overrides)
        return cls(**kw)

    # ---- limits and conventions ----
    @property
    def lower(self):
        return self.params["lower"].copy()

    @property
    def upper(self):
        return self.params["upper"].copy()

    @property
    def candle(self):
        return self.params["candle"].copy()

    @property
    def fold(self):
        """Fold (driver zero); where zero is not allowed, the first whole mrad more than
        LIMIT_MARGIN inside the nearest limit (the driver refuses a setpoint on a limit)."""
        out = np.zeros(5)
        for i, (lo, hi) in enumerate(zip(self.params["lower"], self.params["upper"])):
            if lo + LIMIT_MARGIN >= 0.0:
                out[i] = (math.floor((lo + LIMIT_MARGIN) * 1000.0) + 1) / 1000.0
            elif hi - LIMIT_MARGIN <= 0.0:
                out[i] = -(math.floor((LIMIT_MARGIN - hi) * 1000.0) + 1) / 1000.0
        return out

    def to_candle_zero(self, q):
        """Driver convention -> candle-zero angles (theta = q - candle for j2..j4, candle - q for j1, j5).
        q: 5 values or an (..., 5) array."""
        q = _joints(q, "q")
        return self.params["sign"] * (q - self.params["candle"])

    def from_candle_zero(self, theta):
        """Candle-zero angles -> driver convention (inverse of to_candle_zero); (..., 5) arrays too."""
        theta = _joints(theta, "theta")
        return self.params["candle"] + self.params["sign"] * theta

    def within_limits(self, q, tolerance=0.0):
        return self._k.within_limits(q, tolerance)

    # ---- kinematics ----
    def fk(self, q):
        """4x4 tool pose in arm_link_0 for the 5 joint angles q (driver convention)."""
        return self._k.fk(q)

    def fk_batch(self, q):
        """(N, 5) joint vectors -> (N, 4, 4) poses."""
        return self._k.fk_batch(q)

    def ik_status(self, T, config, q_current=None):
        """(q or None, reason): reason is ``"ok"`` or why there is no solution (STATUSES)."""
        status, q = self._k.ik(T, _config_index(config), q_current)
        return q, STATUSES[status]

    def ik(self, T, config, q_current=None):
        """5 joint angles reaching T in the given configuration, or None.

        ``q_current`` (optional) supplies j1 when T is on the j1 axis with a vertical approach."""
        return self._k.ik(T, _config_index(config), q_current)[1]

    def ik_all(self, T, q_current=None):
        """[(config, q), ...] for every configuration with a solution inside the joint limits."""
        return [(CONFIGS[i], q) for i, (status, q) in enumerate(self._k.ik_all(T, q_current)) if q is not None]

    def ik_nearest(self, T, q_current):
        """(config, q) of the solution cheapest from q_current by K = sum dq^2, or None."""
        q_current = np.asarray(q_current, dtype=float)
        sols = self.ik_all(T, q_current)
        if not sols:
            return None
        return min(sols, key=lambda s: float(np.sum((s[1] - q_current) ** 2)))

    def ik_batch(self, T, config, return_status=False):
        """(N, 4, 4) poses -> (N, 5) joint vectors in one configuration; rows of NaN where unreachable.
        With return_status, also the (N,) reasons as indices into STATUSES."""
        q, status = self._k.ik_batch(T, _config_index(config))
        return (q, status) if return_status else q

    def ik_all_batch(self, T):
        """(N, 4, 4) poses -> (N, 4, 5) solutions (config order CONFIGS, NaN where none) and (N, 4) status."""
        return self._k.ik_all_batch(T)

    def project(self, T, q_current=None):
        """The pose the arm takes for T (orientation projected onto the arm plane), or None when the
        approach axis is normal to the arm plane."""
        return self._k.project(T, q_current)[1]

    def config_of(self, q):
        """Which configuration (CONFIGS) a joint vector belongs to."""
        return CONFIGS[self._k.config_of(q)]

    def linear_path(self, T_from, T_to, step=0.005, angle_step=0.05):
        """(N, 4, 4) poses on the straight line T_from -> T_to every ``step`` m (KDL Path_Line with
        single-axis rotational interpolation; a rotation of ``angle_step`` rad counts as one step).
        T_from itself is not included; the last pose is T_to."""
        return self._k.linear_path(T_from, T_to, step, angle_step)

    def plan(self, q_start, poses, return_configs=False, symmetric_gripper=False, details=False):
        """Joint vectors (N, 5) for the poses: the cheapest chain by sum dq^2 through the (pose x
        configuration) graph, starting at q_start (SPEC §6). Raises UnreachableError naming the
        first pose with no solution.

        return_configs: return (q, configs) instead. symmetric_gripper: a pose may also be taken
        turned by pi about its approach axis (the two fingers grasp the same either way).
        details: return a Plan(q, configs, flipped, cost)."""
        try:
            poses = np.asarray(poses, dtype=float)
        except (TypeError, ValueError):
            raise ValueError("poses must be a 4x4 pose or a sequence of 4x4 poses")
        if poses.shape == (4, 4):
            poses = poses[None]
        if poses.size == 0:
            poses = np.zeros((0, 4, 4))
        r = self._k.plan(q_start, poses, bool(symmetric_gripper))
        if not r["ok"]:
            i = r["failed_index"]
            raise UnreachableError(i, STATUSES[r["failed_status"]], poses[i])
        configs = [CONFIGS[c] for c in r["configs"]]
        if details:
            return Plan(r["q"], configs, list(r["flipped"]), r["cost"])
        if return_configs:
            return r["q"], configs
        return r["q"]

    def __repr__(self):
        p = self.params
        return "YoubotArm(a2=%g, a3=%g, d5=%g, tool_z=%g, j2=(%g, %g))" % (
            p["a2"], p["a3"], p["d5"], p["tool_z"], p["j2_x"], p["j2_z"])


def _joints(q, what):
    try:
        q = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("%s must be 5 joint angles (rad)" % what)
    if q.ndim == 0 or q.shape[-1] != 5:
        raise ValueError("%s must be 5 joint angles (rad), got shape %s" % (what, q.shape))
    if not np.isfinite(q).all():
        raise ValueError("%s contains NaN or infinity" % what)
    return q


# ---- pose helpers (SPEC §6: [x, y, z, roll, pitch, yaw], R = Rz(yaw) Ry(pitch) Rx(roll)) ----
def pose(x, y, z, roll=0.0, pitch=0.0, yaw=0.0):
    """4x4 pose from position (m) and ROS roll/pitch/yaw (rad)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    T = np.eye(4)
    T[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    T[:3, 3] = (x, y, z)
    return T


def flip_gripper(T):
    """The same grasp with the fingers swapped: T turned by pi about its approach (z) axis."""
    T = np.array(T, dtype=float)
    T[:3, :2] *= -1.0
    return T


def pose_to_xyzrpy(T):
    """[x, y, z, roll, pitch, yaw] of a 4x4 pose (inverse of ``pose``)."""
    R = np.asarray(T)[:3, :3]
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    roll = math.atan2(R[2, 1], R[2, 2])
    yaw = math.atan2(R[1, 0], R[0, 0])
    return np.array([T[0][3], T[1][3], T[2][3], roll, pitch, yaw])


def pose_error(T_a, T_b):
    """(dp, drot): per-axis position difference (m) and rotation vector (rad, base axes) from T_a to T_b."""
    T_a, T_b = np.asarray(T_a, dtype=float), np.asarray(T_b, dtype=float)
    dp = T_b[:3, 3] - T_a[:3, 3]
    R = T_b[:3, :3] @ T_a[:3, :3].T
    c = max(-1.0, min(1.0, (np.trace(R) - 1.0) / 2.0))
    angle = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-12:
        return dp, w / 2.0
    if math.pi - angle < 1e-6:  # near pi: axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        axis = np.sqrt(np.clip(np.diag(B), 0.0, None))
        k = int(np.argmax(axis))
        axis = B[k] / math.sqrt(max(B[k, k], 1e-300))
        return dp, axis / np.linalg.norm(axis) * angle
    return dp, w * (angle / (2.0 * math.sin(angle)))


# ---- module-level API on the default arm ----
_DEFAULT = YoubotArm()
CANDLE = _DEFAULT.candle
FOLD = _DEFAULT.fold
LOWER = _DEFAULT.lower
UPPER = _DEFAULT.upper


def default_arm():
    """The shared default YoubotArm() behind the module-level functions."""
    return _DEFAULT


def fk(q):
    return _DEFAULT.fk(q)


def fk_batch(q):
    return _DEFAULT.fk_batch(q)


def ik(T, config, q_current=None):
    return _DEFAULT.ik(T, config, q_current)


def ik_status(T, config, q_current=None):
    return _DEFAULT.ik_status(T, config, q_current)


def ik_all(T, q_current=None):
    return _DEFAULT.ik_all(T, q_current)


def ik_nearest(T, q_current):
    return _DEFAULT.ik_nearest(T, q_current)


def ik_batch(T, config, return_status=False):
    return _DEFAULT.ik_batch(T, config, return_status)


def ik_all_batch(T):
    return _DEFAULT.ik_all_batch(T)


def project(T, q_current=None):
    return _DEFAULT.project(T, q_current)


def config_of(q):
    return _DEFAULT.config_of(q)


def linear_path(T_from, T_to, step=0.005, angle_step=0.05):
    return _DEFAULT.linear_path(T_from, T_to, step, angle_step)


def plan(q_start, poses, return_configs=False, symmetric_gripper=False, details=False):
    return _DEFAULT.plan(q_start, poses, return_configs, symmetric_gripper, details)


def to_candle_zero(q):
    return _DEFAULT.to_candle_zero(q)


def from_candle_zero(theta):
    return _DEFAULT.from_candle_zero(theta)


def within_limits(q, tolerance=0.0):
    return _DEFAULT.within_limits(q, tolerance)

for _f in (fk, fk_batch, ik, ik_status, ik_all, ik_nearest, ik_batch, ik_all_batch, project, config_of, linear_path, plan,
           to_candle_zero, from_candle_zero, within_limits):
    _f.__doc__ = getattr(YoubotArm, _f.__name__).__doc__
