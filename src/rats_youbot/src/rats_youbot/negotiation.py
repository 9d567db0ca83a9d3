"""Handover-point negotiation between a fixed arm (Dummy) and a mobile one (Rose) — SPEC §8
(corrected 2026-12-16), issue 10. ROS-free: the arm geometry (arm base poses in ``map``, a
``rats_ik.YoubotArm``) and Rose's driving are injected, so every rule is unit-tested without a
simulator.

The handover lies in the vertical plane through both arm bases. Coordinates in that plane: ``u``
the horizontal unit vector from the fixed base to the mobile one, ``s`` the horizontal distance
of the fixed arm's tool point from its base along ``u``, ``z`` its height in ``map``, ``pitch`` the
angle of the fixed arm's approach axis below the horizontal (towards the mobile arm). The two
grasps are opposed: the mobile arm's tool frame is the fixed arm's turned by π about its x axis
and shifted by ``tau`` along that x axis (SPEC §8's ξ_B = ⊖ξ_A ⊕ T_τ); x and z stay in the plane,
the finger axis y is normal to it (a 5-DOF arm cannot leave its plane).

One round: the fixed arm proposes a pose (:meth:`FixedSide.propose`); the mobile arm accepts it
when its own IK reaches it and the linear stand-off before it (:meth:`MobileSide.respond`), else
it names a drive along the plane's horizontal line (xy only); the caller drives, localizes, and the
reached, localized pose is the new fact of the next round. ``max_rounds`` rounds without an
accepted pose → :class:`NegotiationFailed` (RATS NEGOTIATION_FAILED, failure class 2).

Rules (``rule``):

* ``ours`` (default): the fixed arm proposes the pose farthest from itself (its motion is more
  accurate than the base's) among the poses whose pitch both arms can hold — preferring one the
  mobile arm reaches from where it stands (then no drive at all); otherwise one the mobile arm can
  reach from some distance in ``[min_distance, max_distance]``. A rejected proposal's drive is
  computed from how far the mobile arm's reach falls short: to the middle of the interval of
  distances from which it reaches that pose. The step shrinks with the remaining error, so the
  thesis' run-18 oscillation between two rejected distances cannot happen.
* ``thesis`` (the thesis' 6.6): the same proposal made without regard to where the mobile arm
  stands; a rejected proposal halves the distance between the bases, or backs off by 10 % of it
  when the distance is below ``thesis_min_distance``, or when the halving would put the mobile
  base where it cannot stand (the drive refuses it: nearer than the table lets it) — see
  :meth:`MobileSide.respond` for the thesis' sentences rule by rule.

Every round is logged (``log`` of the result and of :class:`NegotiationFailed`): the fact it
started from (``distance``, ``mobile_xy``), the proposal, the answer and its reason, the drive's
target and outcome (``drive``: what the drive callback returned, e.g. a refusal) and the reached,
localized pose (``reached_xy``, ``reached_distance``) that becomes the next round's fact.
"""
import math

import numpy as np

import rats_ik
from ros_helpers import params

# the handover step's keys the negotiation shares (config/handover.yaml: rats_core's ~handover/<key>)
STEP_KEYS = ("tau", "standoff", "min_distance", "reach_margin", "max_rounds")
# config/negotiation.yaml: its own constants, their units; the shared ones from the step's declaration
_STEP = params.declared("rats_youbot", "handover", namespace="handover/")
NEGOTIATION_DEFAULTS = dict(params.declared("rats_youbot", "negotiation"), rule=_STEP["negotiation"],
                            **{k: _STEP[k] for k in STEP_KEYS})


class NegotiationFailed(Exception):
    """No accepted pose within ``max_rounds`` (or none exists). ``rounds``: rounds used;
    ``log``: the rounds' records (proposals, answers, drives)."""

    def __init__(self, message, rounds, log):
        super().__init__(message)
        self.message = message
        self.rounds = rounds
        self.log = log


def _rot_x_pi_shift(tau):
    """Rx(π) · Trans(tau, 0, 0): the opposed grasp with the finger offset T_τ."""
    M = np.diag([1.0, -1.0, -1.0, 1.0])
    M[0, 3] = tau
    return M


def opposed(T, tau):
    """The partner's tool pose for tool pose T (4x4): turned by π about T's x axis, shifted by tau
    along it (approach axes opposed, fingers parallel, never on the same spot)."""
    return np.asarray(T, float) @ _rot_x_pi_shift(tau)


def _shift_x(T, d):
    """Poses (N, 4, 4) moved by d along their own x axes."""
    T = np.array(T, float)
    T[..., :3, 3] += d * T[..., :3, 0]
    return T


def plane_poses(origin, u, rho, z, pitch):
    """Tool poses (N, 4, 4) in the vertical plane through ``origin`` (xy) along horizontal unit
    ``u``: tool point at horizontal distance ``rho`` along u and height ``z`` (map); approach z axis
    along u tilted down by ``pitch`` (rad); finger axis y = ẑ × u (normal to the plane); x = y × z.
    rho, z, pitch: arrays broadcast to N."""
    rho, z, pitch = np.broadcast_arrays(np.asarray(rho, float), np.asarray(z, float), np.asarray(pitch, float))
    rho, z, pitch = rho.ravel(), z.ravel(), pitch.ravel()
    u3 = np.array([u[0], u[1], 0.0])
    ez = np.array([0.0, 0.0, 1.0])
    y = np.cross(ez, u3)
    c, s = np.cos(pitch)[:, None], np.sin(pitch)[:, None]
    zax = c * u3 - s * ez
    xax = np.cross(y[None, :], zax)
    T = np.zeros((len(rho), 4, 4))
    T[:, :3, 0] = xax
    T[:, :3, 1] = y
    T[:, :3, 2] = zax
    T[:, 0, 3] = origin[0] + rho * u3[0]
    T[:, 1, 3] = origin[1] + rho * u3[1]
    T[:, 2, 3] = z
    T[:, 3, 3] = 1.0
    return T


class ArmGeometry:
    """One arm for the negotiation: ``base`` = its arm_link_0 in map (4x4), ``arm`` = its
    kinematics (rats_ik.YoubotArm; default the youBot of config/youbot_arm.yaml)."""

    def __init__(self, base, arm=None):
        self.base = np.asarray(base, float)
        self.arm = arm if arm is not None else rats_ik.default_arm()

    @property
    def xy(self):
        return self.base[:2, 3].copy()

    @property
    def shoulder_z(self):
        """Height (map) of the j2 axis: every tool point lies within :attr:`reach` of it vertically."""
        return float(self.base[2, 3] + self.arm.params["base_z"] + self.arm.params["j2_z"])

    @property
    def reach(self):
        p = self.arm.params
        return float(p["a2"] + p["a3"] + p["d5"] + p["tool_z"])

    @property
    def z(self):
        return float(self.base[2, 3])

    def wrist_reach(self, q):
        """Distance (m) of the wrist (j4 axis) from the shoulder (j2 axis) for joint vectors q
        (..., 5; driver convention): the elbow's law of cosines, a2 + a3 when stretched."""
        p = self.arm.params
        theta3 = p["sign"][2] * (np.asarray(q, float)[..., 2] - p["candle"][2])
        a2, a3 = float(p["a2"]), float(p["a3"])
        return np.sqrt(np.maximum(a2 * a2 + a3 * a3 + 2.0 * a2 * a3 * np.cos(theta3), 0.0))

    def reachable(self, T_map, reach_margin=0.0):
        """Bool array (N,): an IK configuration reaches the pose (the symmetric gripper may take
        it turned by π about its approach axis) with the wrist at least ``reach_margin`` m inside
        the stretched arm (:meth:`wrist_reach` <= a2 + a3 - reach_margin)."""
        T_map = np.asarray(T_map, float).reshape(-1, 4, 4)
        ok = np.zeros(len(T_map), bool)
        if len(T_map) == 0:
            return ok
        local = np.linalg.inv(self.base)[None] @ T_map
        limit = float(self.arm.params["a2"] + self.arm.params["a3"]) - float(reach_margin)
        for flip in (np.eye(4), np.diag([-1.0, -1.0, 1.0, 1.0])):
            todo = np.flatnonzero(~ok)
            if len(todo) == 0:
                break
            q, _ = self.arm.ik_all_batch(np.ascontiguousarray(local[todo] @ flip))
            good = np.isfinite(q).all(axis=2)
            if reach_margin > 0:
                with np.errstate(invalid="ignore"):
                    good &= self.wrist_reach(q) <= limit + 1e-12
            ok[todo] = good.any(axis=1)
        return ok

    def reachable_with_standoff(self, T_map, standoff, reach_margin=0.0):
        """The pose and the stand-off pose ``standoff`` m back along its approach axis (and the
        midpoint of the linear stretch between them) are reachable with ``reach_margin``."""
        T_map = np.asarray(T_map, float).reshape(-1, 4, 4)
        ok = self.reachable(T_map, reach_margin)
        for f in (1.0, 0.5):
            idx = np.flatnonzero(ok)
            if len(idx) == 0 or standoff <= 0:
                break
            back = T_map[idx].copy()
            back[:, :3, 3] -= f * standoff * T_map[idx, :3, 2]
            ok[idx] = self.reachable(back, reach_margin)
        return ok


def _runs(mask):
    """[(i0, i1)] inclusive index runs where mask is true."""
    out, start = [], None
    for i, m in enumerate(mask):
        if m and start is None:
            start = i
        elif not m and start is not None:
            out.append((start, i - 1))
            start = None
    if start is not None:
        out.append((start, len(mask) - 1))
    return out


class _Plane:
    """The plane of one round: fixed base F, mobile base M (both ArmGeometry)."""

    def __init__(self, fixed, mobile):
        self.fixed, self.mobile = fixed, mobile
        v = mobile.xy - fixed.xy
        self.d = float(np.hypot(v[0], v[1]))
        if self.d < 1e-6:
            raise ValueError("the two arm bases coincide in xy: no handover plane")
        self.u = v / self.d


class FixedSide:
    """The fixed arm's part: proposals over its own reach and the common pitches."""

    def __init__(self, config):
        self.c = config
        self._cache = {}

    def candidates(self, plane):
        """(s, z, pitch) of the fixed arm's poses, reachable with the stand-off and with their grid
        neighbours (``margin``), sorted farthest first (cached per base pose and plane direction)."""
        key = (plane.fixed.base.round(6).tobytes(), tuple(np.round(plane.u, 6)))
        if key not in self._cache:
            self._cache = {key: self._candidates(plane)}
        return self._cache[key]

    def _candidates(self, plane):
        c, F = self.c, plane.fixed
        g = float(c["grid"])
        S = np.arange(c["s_range"][0], c["s_range"][1] + 1e-9, g)
        Z = F.z + np.arange(c["z_range"][0], c["z_range"][1] + 1e-9, g)
        lo, hi, st = c["pitch_deg"]
        P = np.radians(np.arange(lo, hi + 1e-9, st))
        pp, ss, zz = np.meshgrid(P, S, Z, indexing="ij")
        T_f = plane_poses(F.xy, plane.u, ss, zz, pp)
        rm = float(c["reach_margin"])
        ok = F.reachable_with_standoff(T_f, c["standoff"], rm)
        if c.get("receiver") == "fixed":    # the other side: T_f shifted by 2 tau along its x
            idx = np.flatnonzero(ok)
            ok[idx] = F.reachable_with_standoff(_shift_x(T_f[idx], 2.0 * float(c["tau"])), c["standoff"], rm)
        ok = ok.reshape(pp.shape)
        k = int(round(float(c["margin"]) / g))
        if k > 0:   # erosion in s and z: the neighbours within margin are reachable too
            er = ok.copy()
            for ax in (1, 2):
                for sh in range(1, k + 1):
                    for sign in (1, -1):
                        r = np.roll(ok, sign * sh, axis=ax)
                        edge = [slice(None)] * 3
                        edge[ax] = slice(0, sh) if sign > 0 else slice(-sh, None)
                        r[tuple(edge)] = False
                        er &= r
            ok = er
        idx = np.argwhere(ok)
        cand = np.stack([S[idx[:, 1]], Z[idx[:, 2]], P[idx[:, 0]]], axis=1) if len(idx) else np.zeros((0, 3))
        order = np.lexsort((np.abs(cand[:, 2]), -cand[:, 0]))   # farthest first, then the flattest pitch
        return cand[order]

    def poses(self, plane, cand):
        """(fixed tool poses, mobile tool poses) in map for candidate rows (s, z, pitch)."""
        T_f = plane_poses(plane.fixed.xy, plane.u, cand[:, 0], cand[:, 1], cand[:, 2])
        return T_f, T_f @ _rot_x_pi_shift(float(self.c["tau"]))[None]

    def propose(self, plane, mobile_side, consider_current=True, excluded=()):
        """The proposal of this round, or None when no pose can ever be common. A proposal is a
        dict {s, z, pitch, T_fixed, T_mobile, reachable_now}."""
        cand = self.candidates(plane)
        if excluded:
            keep = np.ones(len(cand), bool)
            for (s, z, p) in excluded:
                keep &= ~((np.abs(cand[:, 0] - s) < 1e-6) & (np.abs(cand[:, 1] - z) < 1e-6)
                          & (np.abs(cand[:, 2] - p) < 1e-6))
            cand = cand[keep]
        # only tool heights the mobile arm can ever reach
        M = plane.mobile
        tau = float(self.c["tau"])
        z_m = cand[:, 1] - tau * np.cos(cand[:, 2])
        cand = cand[np.abs(z_m - M.shoulder_z) <= M.reach]
        if len(cand) == 0:
            return None
        T_f, T_m = self.poses(plane, cand)
        if consider_current:
            now = mobile_side.reaches(plane, T_m, margin=float(self.c["margin"]))
            if now.any():
                i = int(np.argmax(now))
                return self._proposal(cand[i], T_f[i], T_m[i], True)
        # the farthest pose the mobile arm can reach from some allowed distance
        chunk = 64
        for i0 in range(0, len(cand), chunk):
            sl = slice(i0, i0 + chunk)
            iv = mobile_side.intervals(plane, T_m[sl])
            for k, interval in enumerate(iv):
                if interval is not None:
                    i = i0 + k
                    return self._proposal(cand[i], T_f[i], T_m[i], False)
        return None

    @staticmethod
    def _proposal(row, T_f, T_m, now):
        return {"s": float(row[0]), "z": float(row[1]), "pitch": float(row[2]), "T_fixed": T_f, "T_mobile": T_m,
                "reachable_now": bool(now)}


class MobileSide:
    """The mobile arm's part: accept a proposal or name the drive along the plane's line."""

    def __init__(self, config):
        self.c = config

    def _moved(self, plane, T_m, delta):
        """T_m as seen from the mobile base moved ``delta`` m towards the fixed base (= the pose
        moved by +delta along u relative to an unmoved base)."""
        T = np.array(T_m, float).reshape(-1, 4, 4)
        T[:, 0, 3] += delta * plane.u[0]
        T[:, 1, 3] += delta * plane.u[1]
        return T

    def reaches(self, plane, T_m, margin=0.0):
        """Bool (N,): reachable (with the stand-off) from where the mobile base stands, and from
        ``margin`` m nearer and farther along the line."""
        M = plane.mobile
        ok = self._ok(M, T_m)
        if margin > 0:
            for dm in (margin, -margin):
                ok &= self._ok(M, self._moved(plane, T_m, dm))
        return ok

    def _ok(self, M, T_m):
        """Reachable with the stand-off (and, for a mobile receiver, with T_τ on the other side)."""
        so, rm = float(self.c["standoff"]), float(self.c["reach_margin"])
        ok = M.reachable_with_standoff(T_m, so, rm)
        if self.c.get("receiver") == "mobile":
            T_m = np.asarray(T_m, float).reshape(-1, 4, 4)
            idx = np.flatnonzero(ok)
            ok[idx] = M.reachable_with_standoff(_shift_x(T_m[idx], -2.0 * float(self.c["tau"])), so, rm)
        return ok

    def intervals(self, plane, T_m):
        """For each pose: (delta_lo, delta_hi), the moves towards the fixed base (m; < 0 = away)
        from which the mobile arm reaches it with the margin, within [min_distance, max_distance]
        and nearest to the current position; None when no such move exists."""
        c, M = self.c, plane.mobile
        g, so, margin = float(c["grid"]), float(c["standoff"]), float(c["margin"])
        T_m = np.asarray(T_m, float).reshape(-1, 4, 4)
        # the pose's horizontal distance from the mobile base along -u, for the current base
        rel = T_m[:, :2, 3] - M.xy[None]
        r_now = -(rel @ plane.u)
        R = np.arange(0.0, float(c["mobile_reach"]) + 1e-9, g)
        deltas = r_now[:, None] - R[None, :]     # moves towards the fixed base that put each pose at distance R
        d_new = plane.d - deltas
        T = np.repeat(T_m[:, None], len(R), axis=1)
        T[:, :, 0, 3] += deltas * plane.u[0]
        T[:, :, 1, 3] += deltas * plane.u[1]
        ok = self._ok(M, T.reshape(-1, 4, 4)).reshape(deltas.shape)
        ok &= (d_new >= c["min_distance"] - 1e-9) & (d_new <= c["max_distance"] + 1e-9)
        k = int(round(margin / g))
        if k > 0:   # the neighbours within margin are reachable too
            er = ok.copy()
            for sh in range(1, k + 1):
                er[:, :-sh] &= ok[:, sh:]
                er[:, -sh:] = False
                er[:, sh:] &= ok[:, :-sh]
                er[:, :sh] = False
            ok = er
        out = []
        for i in range(len(T_m)):
            runs = _runs(ok[i])
            if not runs:
                out.append(None)
                continue
            di = deltas[i]
            # the run nearest to no move at all
            best = min(runs, key=lambda r: 0.0 if min(di[r[0]], di[r[1]]) <= 0 <= max(di[r[0]], di[r[1]])
                       else min(abs(di[r[0]]), abs(di[r[1]])))
            a, b = di[best[0]], di[best[1]]
            out.append((float(min(a, b)), float(max(a, b))))
        return out

    def respond(self, plane, proposal, rule):
        """{accept: bool, move: m towards the fixed base (rule's step), reason}."""
        T_m = proposal["T_mobile"][None]
        if self.reaches(plane, T_m)[0]:
            return {"accept": True, "move": 0.0, "reason": "reachable"}
        if rule == "thesis":
            # 6.6, sentence by sentence: "Kann Rose diesen Punkt nicht mit einer Armbewegung erreichen,
            # hat sie die Möglichkeit die Punktbestimmung zu verwerfen und sich Dummy zu nähern" (reject,
            # approach); "Die dafür notwendige Bewegung wird entlang der Geraden g ausgeführt, wobei nur
            # die XY-Komponenten genutzt werden" (move along u, xy only); "Da Rose aber auch nicht zu nah
            # an Dummy stehen darf, wird die Distanz zwischen den Robotern halbiert" (move = d / 2);
            # "Unterschreitet die Distanz in der XY-Ebene einen Schwellwert entfernt sich Rose wieder um
            # zehn Prozent der Distanz" (below the threshold: move = -d / 10). The thesis names no
            # threshold: thesis_min_distance is the nearest the two bases may stand (table, plate).
            # ``too_near``: the move when the halving's target is one Rose cannot stand on (negotiate).
            back = {"accept": False, "move": -0.1 * plane.d}
            if plane.d < float(self.c["thesis_min_distance"]):
                back["reason"] = "unreachable; closer than %.2f m: back off 10 %%" % self.c["thesis_min_distance"]
                return back
            back["reason"] = "the halving's target is too near Dummy for Rose to stand: back off 10 %"
            return {"accept": False, "move": 0.5 * plane.d, "reason": "unreachable; halve the distance", "too_near": back}
        iv = self.intervals(plane, T_m)[0]
        if iv is None:
            return {"accept": False, "move": 0.0, "never": True,
                    "reason": "unreachable from every allowed distance"}
        mid = 0.5 * (iv[0] + iv[1])
        return {"accept": False, "move": float(mid),
                "reason": "reach falls short: reachable after a move of %.3f .. %.3f m towards %s" % (iv[0], iv[1], "the fixed arm")}


def negotiate(fixed_base, mobile_base, drive=None, localize=None, config=None, fixed_arm=None, mobile_arm=None,
              log=None):
    """Negotiate the handover pose (see the module doc).

    fixed_base, mobile_base: 4x4 arm_link_0 poses in map (the facts of round 1).
    drive(x, y, move): drive the mobile arm base towards map (x, y) — the base moves by the same
        xy — and return when it stopped (exceptions propagate); None: the mobile arm cannot drive.
        It may return a dict for the round's log; ``{"refused": reason}`` says nothing moved
        because the base cannot stand at (x, y) (the thesis rule then backs off instead).
    localize(): the mobile arm base's new localized 4x4 pose in map (the new fact).
    Returns {rounds, T_fixed, T_mobile, pitch, s, z, distance, log}; raises NegotiationFailed."""
    c = dict(NEGOTIATION_DEFAULTS, **(config or {}))
    if c["rule"] not in ("ours", "thesis"):
        raise ValueError("negotiation rule must be 'ours' or 'thesis', not %r" % (c["rule"],))
    fixed_side, mobile_side = FixedSide(c), MobileSide(c)
    F = ArmGeometry(fixed_base, fixed_arm)
    M = ArmGeometry(mobile_base, mobile_arm)
    rounds = []
    excluded = []
    emit = log or (lambda msg: None)
    for j in range(1, int(c["max_rounds"]) + 1):
        plane = _Plane(F, M)
        prop = fixed_side.propose(plane, mobile_side, consider_current=(c["rule"] == "ours"), excluded=excluded)
        rec = {"round": j, "distance": round(plane.d, 4), "mobile_xy": [round(float(v), 4) for v in M.xy]}
        if prop is None:
            rec.update({"proposal": None, "accept": False, "reason": "no pose both arms can hold"})
            rounds.append(rec)
            emit("negotiation round %d: no pose both arms can hold at any allowed distance" % j)
            raise NegotiationFailed("no handover pose both arms can hold (round %d, bases %.3f m apart)" % (j, plane.d),
                                    j, rounds)
        ans = mobile_side.respond(plane, prop, c["rule"])
        p = prop["T_fixed"][:3, 3]
        rec.update({"proposal": {"xyz": [round(float(v), 4) for v in p], "s": round(prop["s"], 4),
                                 "pitch_deg": round(math.degrees(prop["pitch"]), 2)},
                    "accept": ans["accept"], "reason": ans["reason"], "move": round(ans["move"], 4)})
        rounds.append(rec)
        emit("negotiation round %d: proposal s=%.3f z=%.3f pitch=%.0f deg at distance %.3f m -> %s (%s)"
             % (j, prop["s"], prop["z"], math.degrees(prop["pitch"]), plane.d,
                "accept" if ans["accept"] else "reject, move %.3f m" % ans["move"], ans["reason"]))
        if ans["accept"]:
            return {"rounds": j, "T_fixed": prop["T_fixed"], "T_mobile": prop["T_mobile"], "pitch": prop["pitch"],
                    "s": prop["s"], "z": prop["z"], "distance": plane.d, "log": rounds}
        if ans.get("never"):
            excluded.append((prop["s"], prop["z"], prop["pitch"]))
            continue
        if drive is None or localize is None:
            raise NegotiationFailed("the mobile arm cannot reach the proposal and cannot drive (round %d)" % j, j, rounds)
        target = M.xy - ans["move"] * plane.u
        out = drive(float(target[0]), float(target[1]), float(ans["move"]))
        rec.update(target_xy=[round(float(v), 4) for v in target], drive=out)
        if isinstance(out, dict) and out.get("refused") and ans.get("too_near"):
            # 6.6: Rose may not stand that near Dummy - she backs off by 10 % of the distance instead
            ans = ans["too_near"]
            target = M.xy - ans["move"] * plane.u
            emit("negotiation round %d: the halving's target refused (%s) -> %s, move %.3f m"
                 % (j, out["refused"], ans["reason"], ans["move"]))
            rec.update(reason=ans["reason"], move=round(ans["move"], 4), refused_target_xy=rec["target_xy"],
                       target_xy=[round(float(v), 4) for v in target],
                       drive=drive(float(target[0]), float(target[1]), float(ans["move"])), refused=out)
        M = ArmGeometry(localize(), mobile_arm)     # the reached, localized pose is the new fact
        rec.update(reached_xy=[round(float(v), 4) for v in M.xy],
                   reached_distance=round(float(np.hypot(*(M.xy - F.xy))), 4))
        emit("negotiation round %d: reached (%.3f, %.3f), %.3f m from the fixed arm"
             % (j, M.xy[0], M.xy[1], rec["reached_distance"]))
    raise NegotiationFailed("no accepted handover pose within %d rounds" % int(c["max_rounds"]),
                            int(c["max_rounds"]), rounds)
