"""``pickup`` and ``place`` (SPEC §5): the arm members' tasks, made of their own actions (candle,
move_to_pose, approach, gripper_open/close) and of other members' (the Eye's ``find_obj_near``,
the base's ``loc``/``move_base``), without ROS.

``pickup {object: <memory path>}`` reads ``<path>/size`` ([l, w, h]) and ``<path>/position``
(``{frame, xyz, yaw, source}``; Hawk's xyz is the box centre, Eye's the top-face centre). Each of
at most ``max_attempts`` (10) attempts: candle → measure (``eye_id``'s ``find_obj_near`` when the
member has an eye, else the memory position) → when the object is found, in reach and its estimate
did not move since the last measurement: grasp — 4 cm above with the gripper straight down and the
fingers across the short side → open → approach → close → candle holding it, ``<path>/held_by`` =
the member. Otherwise, when the member has a base (``move_base``), move it so that the object comes
to ``pickup_spot`` in the arm's frame (``loc`` + the correction in map) and measure again. After
the last attempt: candle and PICKUP_FAILED (failure class 1). A grasp that closes on nothing opens,
backs off and counts as an attempt.

``pipeline: thesis`` (the thesis pipeline) is the thesis' pickup and nothing of ours (6.4.1, 7):
after the one drive, measure (Eye); in reach → grasp; else a correction move ("Ausgleichsbewegung")
and measure again, "so oft, bis das Objekt in Reichweite liegt" - up to the "Versuchsschranke,
zehn Versuche" (7: failure 1 is k > 10 corrections); no second measurement to confirm a moved
estimate; a grasp that closes on nothing is a "Fehlgriff" and fails at once (failure 1).

``place {pose | x, y, yaw, frame, object}``: the object's centre pose, or x, y, yaw on the member's
surface (``surface_frame``/``surface_z``: Dummy's table = its mount plane, Rose's floor = map z 0)
→ above → approach → open → retreat → candle; ``<path>/position`` is the placed pose (map when tf
has it), ``held_by`` is deleted.
"""
import math
import time

import numpy as np

import rats_ik
from rats import Action, RatsError
from rats_msgs.error_codes import ErrorCode
from ros_helpers import params

from rats_youbot.handover import HANDOVER_DEFAULTS

PICKUP_DEFAULTS = params.declared("rats_youbot", "pickup")   # config/pickup.yaml: every ~param, its unit

_PATH = {"type": "string", "pattern": "^[a-z0-9_]+(/[a-z0-9_]+)*$"}
_NUM = {"type": "number"}


def _lst(a):
    return [round(float(v), 6) for v in np.asarray(a).ravel()]


def _yaw_of(T):
    return math.atan2(T[1, 0], T[0, 0])


class _ArmTask(Action):
    """Shared helpers: own actions run in this thread under the held arm lock."""

    def own(self, ctx, action, params=None):
        m = self.member
        if action in m.actions:
            return m.run_local(action, params or {}, ctx)
        return ctx.call(m.id, action, params or {}, timeout=m.pickup_config["call_timeout"])

    def grasp_pose(self, centre_local, yaw, h):
        """Tool pose (4×4, arm frame) holding a box of height h centred at centre_local, gripper
        straight down, fingers across the short side (tool y ⟂ the box's long axis at yaw)."""
        c = self.member.pickup_config
        p = np.asarray(centre_local, float) + [0.0, 0.0, h / 2 - c["grasp_depth"] * h]
        return rats_ik.pose(p[0], p[1], p[2], 0.0, math.pi, yaw)

    def above(self, T):
        A = T.copy()
        A[:3, 3] -= self.member.pickup_config["above"] * T[:3, 2]
        return A

    def reachable(self, T):
        m = self.member
        try:
            rats_ik.plan(m.current_q(default=rats_ik.CANDLE), [self.above(T), T], symmetric_gripper=True)
            return True
        except (rats_ik.UnreachableError, ValueError):
            return False

    def map_pose(self, T_local):
        """(frame, T) of a local pose in map when tf has it, else in the arm frame."""
        m = self.member
        local = getattr(m.io, "local_frame", "arm_link_0")
        try:
            return "map", m.lookup("map", local) @ T_local
        except Exception:  # noqa: BLE001 - no tf to map: keep it local
            return local, T_local


_GIVE_UP = object()     # Pickup.attempt: another try cannot help


class _Attempts:
    """One pickup's state across its attempts: the last estimate (``prev``), whether the base or
    the arm moved since (``moved``), why the last attempt failed, the corrections driven."""

    def __init__(self, thesis, n):
        self.thesis, self.n = thesis, n
        self.attempt = self.corrections = 0
        self.prev, self.moved, self.why = None, True, ""


class Pickup(_ArmTask):
    id = "pickup"
    description = "pick up the object at a memory path: measure (Eye), correct the base, grasp from 4 cm above, candle holding it"
    schema = {"type": "object", "required": ["object"], "additionalProperties": False,
              "properties": {"object": _PATH}}

    def cost(self, ctx):
        return 30.0

    def measure(self, ctx, path, size):
        """(centre in the arm frame (3,), yaw) or None (not found); the memory position without an eye."""
        m = self.member
        c = m.pickup_config
        pos, top = None, False
        if c["eye_id"]:
            try:
                res = ctx.call(c["eye_id"], "find_obj_near", {"object": path}, timeout=c["call_timeout"])
                pos, top = res.get("position"), True
            except RatsError as e:
                if e.code in (ErrorCode.ABORTED_BY_CORE, ErrorCode.MEMBER_LOST):
                    raise       # canceled, or the Eye died: not a miss to correct for
                m.log.info("%s pickup: %s did not find %s: %s" % (m.id, c["eye_id"], path, e.message))
                return None
        else:
            pos = ctx.memory.get(path + "/position", None)
            top = bool(pos) and pos.get("source") == "eye"
        return self.to_local(pos, size, top)

    def to_local(self, pos, size, top):
        if not isinstance(pos, dict) or len(pos.get("xyz") or []) != 3:
            return None
        x, y, z = (float(v) for v in pos["xyz"])
        T = rats_ik.pose(x, y, z - (size[2] / 2 if top else 0.0), 0.0, 0.0, float(pos.get("yaw", 0.0)))
        T = self.member.to_local(T, pos.get("frame", "map"))
        return T[:3, 3].copy(), _yaw_of(T)

    def correction(self, ctx, centre):
        """Drive the base so that the object comes to pickup_spot; False when there is no base."""
        m = self.member
        c = m.pickup_config
        if "move_base" not in m.actions and not m.mobile:
            return False
        d = np.array([centre[0] - c["pickup_spot"][0], centre[1] - c["pickup_spot"][1], 0.0])
        if np.hypot(d[0], d[1]) < c["min_correction"]:
            return False
        local = getattr(m.io, "local_frame", "arm_link_0")
        try:
            R = m.lookup("map", local)[:3, :3]
        except Exception as e:  # noqa: BLE001
            raise RatsError(ErrorCode.PRECONDITION, "%s pickup: no tf map -> %s for the base correction: %s"
                            % (m.id, local, e))
        dm = R @ d
        loc = self.own(ctx, "loc")
        target = {"x": float(loc["x"] + dm[0]), "y": float(loc["y"] + dm[1])}
        if m.base_accept is not None:   # the next attempt measures again: a correction ending near is driven
            target["accept"] = float(m.base_accept)
        ctx.feedback(0.0, "base correction by (%.3f, %.3f) m in map" % (dm[0], dm[1]))
        self.own(ctx, "move_base", target)
        return True

    def execute(self, ctx):
        m = self.member
        c = m.pickup_config
        path = ctx.params["object"]
        size = self.check_request(ctx, path)
        thesis = c["pipeline"] == "thesis"
        # the thesis' bound is on the corrections (7: "Versuchsschranke, zehn Versuche", k > 10 = failure 1):
        # 10 corrections between 11 measurements
        n = int(c["max_attempts"]) + (1 if thesis else 0)
        run = _Attempts(thesis, n)
        with m.locked("arm", ctx):
            for attempt in range(1, n + 1):
                run.attempt = attempt
                ctx.feedback((attempt - 1) / n, "attempt %d of %d" % (attempt, n))
                out = self.attempt(ctx, run, path, size)
                if out is _GIVE_UP:
                    break
                if out is not None:
                    return out
            self.own(ctx, "candle")
            raise RatsError(ErrorCode.PICKUP_FAILED, "%s pickup: %s not picked after %d attempt(s), %d correction(s) (%s); "
                            "arm in candle" % (m.id, path, run.attempt, run.corrections, run.why or "no grasp"),
                            {"attempts": run.attempt, "corrections": run.corrections})

    def check_request(self, ctx, path):
        """The object's size [l, w, h] from memory; RatsError before anything moves when it, the
        position (without an eye), an empty gripper or the pipeline is missing."""
        m = self.member
        c = m.pickup_config
        size = ctx.memory.get(path + "/size", None)
        if not (isinstance(size, list) and len(size) == 3 and all(isinstance(v, (int, float)) and v > 0 for v in size)):
            raise RatsError(ErrorCode.MISSING_PARAM, "%s pickup: %s/size must be [l, w, h] > 0 (got %r)" % (m.id, path, size))
        if not c["eye_id"] and ctx.memory.get(path + "/position", None) is None:
            raise RatsError(ErrorCode.MISSING_PARAM, "%s pickup: no %s/position in memory" % (m.id, path))
        if m.holding:
            raise RatsError(ErrorCode.PRECONDITION, "%s pickup: the gripper already holds something" % m.id)
        if c["pipeline"] not in ("ours", "thesis"):
            raise RatsError(ErrorCode.SCHEMA, "%s pickup: pipeline must be ours or thesis, not %r" % (m.id, c["pipeline"]))
        return size

    def attempt(self, ctx, run, path, size):
        """One attempt: candle, measure, then a grasp, a base correction or a measurement again.
        The task's result when it holds the object, _GIVE_UP when another try cannot help, else None."""
        c = self.member.pickup_config
        self.own(ctx, "candle")
        meas = self.measure(ctx, path, size)
        if meas is None and c["eye_id"]:        # the eye saw nothing: go by the memory position
            self.by_memory(ctx, run, path, size)
            return None
        if meas is None:
            raise RatsError(ErrorCode.MISSING_PARAM, "%s pickup: %s/position is not a pose" % (self.member.id, path))
        centre, yaw = meas
        shift = None if run.prev is None else float(np.linalg.norm(centre - run.prev))
        # ours: a moved estimate is measured again before it is trusted; the thesis trusts each one
        stable = run.thesis or run.moved or shift is None or shift <= c["stable_tolerance"]
        run.prev = centre
        T = self.grasp_pose(centre, yaw, float(size[2]))
        if not stable:                          # measure again before trusting it
            run.why, run.moved = "the estimate moved by %.3f m between measurements" % shift, False
            return None
        if not self.reachable(T):
            return self.out_of_reach(ctx, run, centre)
        if not self.grasp(ctx, run, T, centre):
            return _GIVE_UP if run.thesis else None   # 7: "oder einem Fehlgriff" - failure 1 at once
        return self.lift(ctx, run, path, size, T)

    def by_memory(self, ctx, run, path, size):
        """The eye saw nothing: a base correction towards the memory position (none in the thesis'
        last attempt), then measure again."""
        c = self.member.pickup_config
        run.why = "not found by %s" % c["eye_id"]
        mem = self.to_local(ctx.memory.get(path + "/position", None), size, False)
        if (run.thesis and run.attempt == run.n) or mem is None or not self.correction(ctx, mem[0]):
            run.moved = False
        else:
            run.moved, run.corrections = True, run.corrections + 1
        run.prev = None

    def out_of_reach(self, ctx, run, centre):
        """The grasp is out of reach: a base correction (None: measure again) or _GIVE_UP."""
        run.why = "out of reach at %s" % _lst(centre)
        if run.thesis and run.attempt == run.n:     # an 11th correction: beyond the thesis' bound
            return _GIVE_UP
        run.moved = self.correction(ctx, centre)
        run.corrections += 1 if run.moved else 0
        if not run.moved and not self.member.pickup_config["eye_id"]:   # no base, no eye: another try cannot differ
            return _GIVE_UP
        return None

    def grasp(self, ctx, run, T, centre):
        """Above the grasp, open, approach, close: True when holding; else open and back up."""
        c = self.member.pickup_config
        self.own(ctx, "move_to_pose", {"pose": self.above(T).tolist(), "symmetric_gripper": True})
        self.own(ctx, "gripper_open")
        self.own(ctx, "approach", {"distance": c["above"]})
        if self.own(ctx, "gripper_close").get("holding"):
            return True
        run.why = "the gripper closed on nothing at %s" % _lst(centre)
        self.own(ctx, "gripper_open")
        self.own(ctx, "approach", {"distance": -c["above"]})
        run.moved, run.prev = True, None
        return False

    def lift(self, ctx, run, path, size, T):
        """Candle with the object; the memory learns who holds it; the task's result."""
        m = self.member
        self.own(ctx, "candle")
        if not m.holding:
            raise RatsError(ErrorCode.PICKUP_FAILED, "%s pickup: lost %s while lifting" % (m.id, path))
        m.held_object = path
        m.held_grasp = {"depth": m.pickup_config["grasp_depth"] * float(size[2]), "size": [float(v) for v in size]}
        ctx.memory.set(path + "/held_by", m.id)
        # a centred grasp: the handover reads the giver's offset here (a stale one from an
        # earlier handover would shift the receiver's grasp)
        ctx.memory.set("handover/grasp/%s" % m.id, 0.0)
        ctx.feedback(1.0, "holding %s" % path)
        return {"attempts": run.attempt, "corrections": run.corrections, "held_by": m.id,
                "grasp": _lst(rats_ik.pose_to_xyzrpy(T))}


class Place(_ArmTask):
    id = "place"
    description = "put the held object down: its centre pose, or x, y, yaw on the surface (frame, default map)"
    schema = {"type": "object", "additionalProperties": False,
              "properties": {"pose": {"type": "array", "items": _NUM, "minItems": 6, "maxItems": 6},
                             "x": _NUM, "y": _NUM, "yaw": _NUM, "frame": {"type": "string"},
                             "object": _PATH},
              "oneOf": [{"required": ["pose"]}, {"required": ["x", "y"]}]}

    def cost(self, ctx):
        return 20.0

    def target_local(self, ctx, h):
        """The object's centre pose (4×4) in the arm frame."""
        m = self.member
        c = m.pickup_config
        p = ctx.params
        frame = p.get("frame", "map")
        if "pose" in p:
            if not all(math.isfinite(v) for v in p["pose"]):
                raise RatsError(ErrorCode.SCHEMA, "%s place: pose contains NaN or infinity" % m.id)
            return m.to_local(rats_ik.pose(*p["pose"]), frame)
        vals = [float(p["x"]), float(p["y"]), float(p.get("yaw", 0.0))]
        if not all(math.isfinite(v) for v in vals):
            raise RatsError(ErrorCode.SCHEMA, "%s place: x, y, yaw must be finite" % m.id)
        T = m.to_local(rats_ik.pose(vals[0], vals[1], 0.0, 0.0, 0.0, vals[2]), frame)
        T[2, 3] = self.surface_z(m) + h / 2
        return T

    @staticmethod
    def surface_z(m):
        """The surface's height in the arm frame."""
        c = m.pickup_config
        return m.to_local(rats_ik.pose(0.0, 0.0, c["surface_z"], 0.0, 0.0, 0.0), c["surface_frame"] or "local")[2, 3]

    def held_offset(self, ctx, grasp, h):
        """(offset m along the tool x from the tool point to the object's centre, tool point depth
        below the object's top). Picked by this member: centred, ``grasp_depth`` of the height.
        Taken over in a handover (no pickup here): the offset the handover wrote to memory
        (``handover/grasp/<id>``); the receiver's tool point ``insertion`` past the giver's, which
        held the object ``grasp_depth`` of its height deep (the same pickup settings): depth
        h (1 - grasp_depth) + insertion below the face at the receiver's palm."""
        if grasp.get("depth") is not None:
            return float(grasp.get("offset", 0.0)), float(grasp["depth"])
        m = self.member
        offset = ctx.memory.get("handover/grasp/%s" % m.id, 0.0)
        cfg = ctx.memory.get("handover/config", None)
        insertion = (cfg or {}).get("insertion", HANDOVER_DEFAULTS["insertion"]) if isinstance(cfg, dict) \
            else HANDOVER_DEFAULTS["insertion"]
        offset = float(offset) if isinstance(offset, (int, float)) else 0.0
        return offset, h * (1.0 - float(m.pickup_config["grasp_depth"])) + float(insertion)

    def release_pose(self, Tc, h, offset, depth):
        """(tool pose, symmetric) that puts the held object's centre at Tc, or (None, _). A centred
        grasp may turn by π about the approach axis; an off-centre one is planned both ways round
        (the object's long axis along the tool x either way) and never flipped afterwards."""
        m = self.member
        yaw = _yaw_of(Tc)
        # the fingertips (the tool point) never go below the release height above the surface:
        # fingers reaching past the object (a handover's receiver grips its whole height) let it
        # drop the rest
        z = max(Tc[2, 3] + h / 2 - depth, self.surface_z(m) + m.pickup_config["release_height"])
        if abs(offset) < 1e-4:
            T = rats_ik.pose(Tc[0, 3], Tc[1, 3], z, 0.0, math.pi, yaw)
            return (T, True) if self.reachable(T) else (None, True)
        best = None
        for psi in (yaw, yaw + math.pi):
            T = rats_ik.pose(Tc[0, 3], Tc[1, 3], z, 0.0, math.pi, psi)
            T[:3, 3] -= offset * T[:3, 0]
            try:
                p = rats_ik.plan(m.current_q(default=rats_ik.CANDLE), [self.above(T), T], details=True)
            except (rats_ik.UnreachableError, ValueError):
                continue
            if best is None or p.cost < best[0]:
                best = (p.cost, T)
        return (None, False) if best is None else (best[1], False)

    def execute(self, ctx):
        m = self.member
        c = m.pickup_config
        if not m.holding:
            raise RatsError(ErrorCode.PRECONDITION, "%s place: the gripper holds nothing" % m.id)
        path = ctx.params.get("object") or getattr(m, "held_object", None)
        grasp = getattr(m, "held_grasp", None) or {}
        size = grasp.get("size") or (ctx.memory.get(path + "/size", None) if path else None)
        if not size:
            raise RatsError(ErrorCode.MISSING_PARAM, "%s place: the held object's size is unknown (give object)" % m.id)
        h = float(size[2])
        offset, depth = self.held_offset(ctx, grasp, h)
        with m.locked("arm", ctx):
            Tc = self.target_local(ctx, h)
            Tc[2, 3] += c["release_height"]
            T, symmetric = self.release_pose(Tc, h, offset, depth)
            if T is None:
                raise RatsError(ErrorCode.UNREACHABLE, "%s place: %s is out of reach" % (m.id, _lst(Tc[:3, 3])))
            self.own(ctx, "move_to_pose", {"pose": self.above(T).tolist(), "symmetric_gripper": symmetric})
            self.own(ctx, "approach", {"distance": c["above"]})
            self.own(ctx, "gripper_open")
            self.own(ctx, "approach", {"distance": -c["above"]})
            self.own(ctx, "candle")
            Tc[2, 3] -= c["release_height"]
            frame, Tm = self.map_pose(Tc)
            if path:
                ctx.memory.set(path + "/position", {"frame": frame, "xyz": _lst(Tm[:3, 3]), "yaw": round(_yaw_of(Tm), 6),
                                                    "stamp": time.time(), "source": m.id})
                try:
                    ctx.memory.delete(path + "/held_by")
                except RatsError:
                    pass
            m.held_object = m.held_grasp = None
            return {"object": path, "frame": frame, "xyz": _lst(Tm[:3, 3]), "yaw": round(_yaw_of(Tm), 6)}
