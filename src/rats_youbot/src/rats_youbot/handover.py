"""The youBot handover (SPEC §8, §10; issue 10): the arm members' handover actions and the core's
``handover`` task step with the thesis' three variants (figure 22).

Member actions (appended to every :class:`rats_youbot.member.ArmMember`; poses are tool poses,
4x4 or [x, y, z, roll, pitch, yaw], in ``frame``, default ``map``):

| id | params | result |
|---|---|---|
| ``arm_base`` | ``{frame: "map"}`` | ``{pose: 4x4 of arm_link_0, frame, holding, mobile}``; no motion |
| ``handover_prepare`` | ``{pose, frame, standoff: 0.04, open: false, dry_run: false}`` | moves to ``standoff`` m back along the pose's approach (z) axis — the linear stretch to the pose is planned first (UNREACHABLE, no motion, if any of it is out of reach); ``open`` opens the gripper first; ``{q, pose, target}``; ``dry_run``: no motion, ``pose`` = the planned pose at ``pose`` (which way the symmetric gripper turns) |
| ``handover_approach`` | ``{distance: 0.04, step: 0.005, frame}`` | linear along +z (the approach), ``{q, pose, ...}`` |
| ``handover_retreat`` | ``{distance: 0.04, step: 0.005, frame}`` | linear along −z, ``{q, pose, ...}`` |

``pose`` in the results: the reached tool pose (forward kinematics of the joint states) in ``frame``.

The core step (``handover: {giver, receiver, variant}``; the core registers it by importing
``~handover_module: rats_youbot.handover_core``): the negotiation of :mod:`rats_youbot.negotiation`
between the fixed and the mobile arm (the one whose member offers ``move_base``), then the
variant's sequence. In give, A is the giver; in take and rendezvous, A is the receiver and B the
giver. Coordination messages (acks and releases the core relays from one robot to the other;
the negotiation's are not counted):

* **give** (k = 4): A to the pose → *ack A→B* → B opened to the stand-off, approach, close →
  *ack B→A* → A opens → *ack A→B* → B retreats → *release B→A* → both candle.
* **take** (k = 5): A opened to the pose → *request A→B* → B to the stand-off, approach →
  *ack B→A* → A closes → *ack A→B* → B opens → *ack B→A* → A retreats → *release A→B* → both candle.
* **rendezvous** (k = 5): A (opened) and B at once to the stand-off and approach → *ack A→B*,
  *ack B→A* → A closes → *ack A→B* → B opens → *ack B→A* → A retreats → *release A→B* → both candle.

The giver never opens before the receiver's close reports ``holding``; a receiver that misses the
grasp opens, retreats, and the task fails with HANDOVER_FAILED (class 3) while the giver keeps
the object (both arms end in candle). Each handover logs ``{variant, k, j, t, t_parts, iota, ...}``
in the task result (``handovers``), in memory under ``handover/log/<n>`` and on rosconsole: k
counted from the messages actually sent, j = negotiation rounds, t and t_parts in seconds (wall;
t_parts: SPEC §8's terms, ``near_X`` X's linear approach and ``near_X_retreat`` its retreat),
iota (m) = the object's displacement by the transfer from the robots' own sensing: the distance
between the receiver's grasp (its reached tool pose) and where the giver's reached tool pose puts
the grasp (the opposed frame with T_τ).

Configuration: :data:`HANDOVER_DEFAULTS`, overridden by the core's private params (``~negotiation``:
ours | thesis, ``~handover_tau``, ``~handover_insertion``, ``~handover_standoff``, ``~handover_min_distance``,
``~handover_reach_margin``, all m) and by the
memory entry ``handover/config`` (a mapping with the same keys as HANDOVER_DEFAULTS).
"""
import math
import threading
import time

import numpy as np

import rats_ik
from rats import Action, RatsError
from rats.handover import set_handover
from rats_msgs.error_codes import ErrorCode

from rats_youbot import negotiation as N
from rats_youbot.member import POSE_SCHEMA, Approach, ArmAction, _qlist, plan_to_pose

REQUIRED_ACTIONS = ("arm_base", "handover_prepare", "handover_approach", "handover_retreat", "gripper_open",
                    "gripper_close", "candle")
K_EXPECTED = {"give": 4, "take": 5, "rendezvous": 5}
# an arm that stalls short of its handover target is blocked by something it was not told of: in lab_sim
# (the thesis pipeline) Rose's localization put her 24 cm from where she was - her base had slid into
# Dummy's table on the y axis - and Dummy's arm ran into hers
BLOCKED_HINT = (" - blocked on the way: the arms or the object met, most likely because the mobile arm is not "
                "where its localization puts it")

HANDOVER_DEFAULTS = {
    "negotiation": "ours",     # ours | thesis (rats_youbot.negotiation)
    "tau": 0.026,              # m, T_τ along the giver's tool x axis: one finger width (0.016 m) + 0.010 m clear
    "insertion": 0.006,        # m, the receiver's fingertips past the giver's along its approach. The giver
                               # holds the eraser 9 of 12 mm deep (pickup's grasp_depth 0.75; half the height
                               # let it squeeze out of Rose's fingers while she drove, lab_sim): 3 mm stick
                               # out, and the receiver's fingers, T_tau beside the giver's (never on them),
                               # hold 9 mm as well - with their tips 3 mm short of the far face, so a place
                               # afterwards does not put them into the table
    "standoff": 0.04,          # m, linear approach / retreat along the tool z axes
    "step": 0.005,             # m, waypoint spacing of the linear stretches
    "min_distance": 0.45,      # m, closest xy distance between the arm bases
    "reach_margin": N.NEGOTIATION_DEFAULTS["reach_margin"],   # m, both wrists this far inside the stretched
                               # arm at the handover pose and its stand-off stretch (rats_youbot.negotiation)
    "rendezvous_min_share": 0.25,  # of the stand-off: in rendezvous each arm approaches at least this part
                               # of it linearly (the shares follow the arms' joint effort, see rendezvous_shares)
    "max_rounds": 10,          # negotiation rounds (failure class 2 beyond)
    "call_timeout": 120.0,     # s wall, one member action
}


# ---- member actions ----------------------------------------------------------------------------
def _map_pose(member, T_local, frame):
    """A local (arm_link_0) tool pose in ``frame`` (list of lists, rounded)."""
    if frame in ("local", "", getattr(member.io, "local_frame", "arm_link_0")):
        T = T_local
    else:
        T = _lookup(member, frame) @ T_local
    return [[round(float(v), 9) for v in row] for row in T]


def _lookup(member, frame):
    """arm_link_0 in ``frame`` (4x4) or PRECONDITION."""
    local = getattr(member.io, "local_frame", "arm_link_0")
    try:
        return np.asarray(member.io.lookup(frame, local, 2.0), float)
    except Exception as e:
        raise RatsError(ErrorCode.PRECONDITION, "%s: cannot transform %s into %s: %s" % (member.id, local, frame, e))


def _stretch_effort(plan):
    """The largest joint change (rad) of a dry-run plan's linear stretch (stand-off → pose), None
    when the plan does not tell."""
    try:
        return float(np.max(np.abs(np.asarray(plan["q"], float) - np.asarray(plan["q_standoff"], float))))
    except (KeyError, TypeError, ValueError):
        return None


def rendezvous_shares(standoff, effort_a, effort_b, min_share=0.25):
    """How much of the stand-off each arm approaches linearly in a rendezvous, (s_A, s_B) m with
    s_A + s_B = ``standoff``: the two close the gap together, so their last stretches start the
    same ``standoff`` apart as give's and take's one arm does, and each share is inversely
    proportional to the arm's joint effort per metre of it (``effort_*``: the largest joint change
    over the whole stand-off, rad) - a linear stretch is velocity-bound in joint space, so both
    arrive together instead of the arm near full stretch crawling the whole way. Each share is at
    least ``min_share`` of the stand-off; unknown efforts split it evenly."""
    so = float(standoff)
    lo = max(0.0, min(0.5, float(min_share))) * so
    if not effort_a or not effort_b or effort_a <= 0 or effort_b <= 0:
        return so / 2.0, so / 2.0
    s_a = so * effort_b / (effort_a + effort_b)
    s_a = min(max(s_a, lo), so - lo)
    return s_a, so - s_a


class ArmBase(Action):
    id = "arm_base"
    description = "pose of this arm's base (arm_link_0) in a frame (default map), whether it holds something, whether it drives"
    schema = {"type": "object", "additionalProperties": False,
              "properties": {"frame": {"type": "string", "default": "map"}}}

    def cost(self, ctx):
        return 0.05

    def execute(self, ctx):
        m = self.member
        frame = ctx.params.get("frame", "map")
        T = _lookup(m, frame)
        q = m.current_q()
        return {"pose": [[round(float(v), 6) for v in row] for row in T], "frame": frame,
                "holding": bool(m.holding), "mobile": "move_base" in m.actions,
                "q": None if q is None else _qlist(q)}


class HandoverPrepare(ArmAction):
    id = "handover_prepare"
    description = ("to the handover pose's stand-off (m back along its approach axis; the linear stretch is "
                   "planned first), optionally opening the gripper first")
    schema = {"type": "object", "required": ["pose"], "additionalProperties": False,
              "properties": {"pose": POSE_SCHEMA, "frame": {"type": "string", "default": "map"},
                             "standoff": {"type": "number", "minimum": 0.0, "maximum": 0.2},
                             "step": {"type": "number", "minimum": 0.001, "maximum": 0.05},
                             "open": {"type": "boolean", "default": False},
                             "dry_run": {"type": "boolean", "default": False}}}

    def plan(self, ctx, q_now):
        """(q at the stand-off, the stand-off pose (local), q at the pose); read-only."""
        p, _, poses = plan_to_pose(self.member, self.id, ctx, "map", q_now,
                                   standoff=float(ctx.params.get("standoff", HANDOVER_DEFAULTS["standoff"])),
                                   step=float(ctx.params.get("step", HANDOVER_DEFAULTS["step"])),
                                   symmetric_gripper=True)
        return p.q[0], poses[0], p.q[-1]

    def target(self, ctx, q_now):
        return self.plan(ctx, q_now)[0]

    def execute(self, ctx):
        m = self.member
        frame = ctx.params.get("frame", "map")
        if ctx.params.get("dry_run"):    # the plan only: the pose the arm would take at the handover pose
            q, pre, q_end = self.plan(ctx, m.require_q())
            return {"q": _qlist(q_end), "q_standoff": _qlist(q), "pose": _map_pose(m, rats_ik.fk(q_end), frame),
                    "target": _map_pose(m, pre, frame), "dry_run": True}
        if ctx.params.get("open"):
            m.run_local("gripper_open", {}, ctx)
        with m.arm_locked(ctx):
            q_now = m.require_q()
            q, pre, _ = self.plan(ctx, q_now)
            res = m.move_arm(q, ctx, what="handover stand-off")
            out = self.result(res)
            out.update({"pose": _map_pose(m, rats_ik.fk(res.q), frame), "target": _map_pose(m, pre, frame)})
            return out


class _Linear(Approach):
    sign = 1.0
    schema = {"type": "object", "additionalProperties": False,
              "properties": {"distance": {"type": "number", "minimum": 0.0, "maximum": 0.2},
                             "step": {"type": "number", "minimum": 0.001, "maximum": 0.05},
                             "frame": {"type": "string", "default": "map"}}}

    def waypoints(self, ctx, q_now):
        p = dict(ctx.params)
        p["distance"] = self.sign * float(p.get("distance", HANDOVER_DEFAULTS["standoff"]))
        p.pop("frame", None)
        return super().waypoints(ctx.child(params=p), q_now)

    def execute(self, ctx):
        out = super().execute(ctx)
        frame = ctx.params.get("frame", "map")
        m = self.member
        out["pose"] = _map_pose(m, rats_ik.pose(*out["pose"]), frame)
        out["target"] = _map_pose(m, rats_ik.pose(*out["target"]), frame)
        return out


class HandoverApproach(_Linear):
    id = "handover_approach"
    description = "linear approach along the gripper z axis (default the 0.04 m stand-off, 5 mm steps)"
    sign = 1.0


class HandoverRetreat(_Linear):
    id = "handover_retreat"
    description = "linear retreat against the gripper z axis (default 0.04 m, 5 mm steps)"
    sign = -1.0


ACTION_CLASSES = (ArmBase, HandoverPrepare, HandoverApproach, HandoverRetreat)


def add_handover_actions(member):
    """Append the handover actions to an ArmMember (its node calls this)."""
    for cls in ACTION_CLASSES:
        member.add_action(cls(member))
    return member


# ---- the core step -----------------------------------------------------------------------------
def _as_matrix(v):
    """A 4x4 pose from a member's (rounded) JSON: the rotation re-orthonormalised (SVD)."""
    T = np.array(v, float)
    if T.shape == (4, 4):
        U, _, Vt = np.linalg.svd(T[:3, :3])
        T[:3, :3] = U @ Vt
        T[3] = (0.0, 0.0, 0.0, 1.0)
    return T


class Messages:
    """The coordination messages the core relays between the robots (k counts them)."""

    def __init__(self, ctx, clock, log):
        self.ctx, self.clock, self.log = ctx, clock, log
        self.sent = []
        self.t0 = clock()

    def send(self, frm, to, kind):
        self.sent.append({"from": frm, "to": to, "kind": kind, "t": round(self.clock() - self.t0, 3)})
        self.log("info", "handover message %d: %s -> %s (%s)" % (len(self.sent), frm, to, kind))
        self.ctx.feedback(0.5, "handover: %s -> %s %s" % (frm, to, kind))


class YoubotHandover:
    """The core's handover step; ``config()`` returns the HANDOVER_DEFAULTS overrides, ``log(level,
    msg)`` logs (rosconsole in the core), ``clock()`` wall seconds."""

    def __init__(self, config=None, log=None, clock=time.monotonic):
        self.config = config or (lambda: {})
        self.log = log or _rosconsole
        self.clock = clock

    # -- helpers ---------------------------------------------------------------------------------
    def _cfg(self, ctx):
        c = dict(HANDOVER_DEFAULTS)
        c.update(self.config() or {})
        try:
            extra = ctx.memory.get("handover/config", None)
        except Exception:
            extra = None
        if isinstance(extra, dict):
            c.update({k: v for k, v in extra.items() if k in HANDOVER_DEFAULTS})
        if c["negotiation"] not in ("ours", "thesis"):
            raise RatsError(ErrorCode.SCHEMA, "handover: negotiation must be ours or thesis, not %r" % (c["negotiation"],))
        return c

    def _timed(self, parts, name, fn, *a):
        t = self.clock()
        try:
            return fn(*a)
        finally:
            parts[name] = round(parts.get(name, 0.0) + self.clock() - t, 3)

    @staticmethod
    def _parallel(*calls):
        """Run callables at once; the results in order; the first RatsError re-raised after all end."""
        box = [None] * len(calls)
        errs = [None] * len(calls)

        def run(i, f):
            try:
                box[i] = f()
            except Exception as e:      # re-raised below
                errs[i] = e
        ts = [threading.Thread(target=run, args=(i, f), daemon=True) for i, f in enumerate(calls)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        for e in errs:
            if e is not None:
                raise e
        return box

    # -- the step ----------------------------------------------------------------------------------
    def __call__(self, ctx, giver, receiver, variant, timeout=None):
        if variant not in K_EXPECTED:
            raise RatsError(ErrorCode.SCHEMA, "handover variant must be one of give, take, rendezvous, not %r" % (variant,))
        cfg = self._cfg(ctx)
        to = float(timeout) if timeout else float(cfg["call_timeout"])
        t0 = self.clock()

        def call(agent, action, params=None):
            return ctx.call(agent, action, params or {}, to)

        info = dict(zip((giver, receiver), self._parallel(lambda: call(giver, "arm_base"),
                                                          lambda: call(receiver, "arm_base"))))
        if not info[giver]["holding"]:
            raise RatsError(ErrorCode.PRECONDITION, "handover: the giver %s holds nothing" % giver)
        if info[receiver]["holding"]:
            raise RatsError(ErrorCode.PRECONDITION, "handover: the receiver %s already holds something" % receiver)

        # -- negotiation (fixed arm proposes, mobile arm accepts or drives) --
        mobile = [m for m in (receiver, giver) if info[m].get("mobile")]
        mob = mobile[0] if mobile else receiver
        fix = giver if mob == receiver else receiver
        delta = self._grasp_offset(ctx, giver)
        shift = max(float(cfg["tau"]), 2.0 * abs(delta))
        t_neg = self.clock()
        try:
            neg = self._negotiate(ctx, call, fix, mob, info, cfg, shift, "fixed" if receiver == fix else "mobile")
        except RatsError as e:
            if e.code != ErrorCode.NEGOTIATION_FAILED:
                raise
            # failure class 2: its rounds go into the handover log too, so that a run can be read afterwards
            log = {"variant": variant, "giver": giver, "receiver": receiver, "j": (e.params or {}).get("j"),
                   "negotiation": {"rule": cfg["negotiation"], "rounds": (e.params or {}).get("rounds") or []},
                   "t": round(self.clock() - t0, 3), "t_parts": {"negotiation": round(self.clock() - t_neg, 3)},
                   "error_code": int(e.code), "error_message": e.message}
            self._store(ctx, log, failed=True)
            e.params = dict(e.params or {}, handover=log)
            raise
        t_neg = round(self.clock() - t_neg, 3)
        T = {fix: neg["T_fixed"], mob: neg["T_mobile"]}
        log = {"variant": variant, "giver": giver, "receiver": receiver, "j": neg["rounds"],
               "negotiation": {"rule": cfg["negotiation"], "rounds": neg["log"],
                               "point": [round(float(v), 4) for v in neg["T_fixed"][:3, 3]],
                               "pitch_deg": round(math.degrees(neg["pitch"]), 2), "distance": round(neg["distance"], 4)}}
        msgs = Messages(ctx, self.clock, self.log)
        parts = {"negotiation": t_neg}
        try:
            iota, delta_r = self._run(variant, call, giver, receiver, T, cfg, msgs, parts, delta, shift, log)
        except RatsError as e:
            log.update({"k": len(msgs.sent), "messages": msgs.sent, "t": round(self.clock() - t0, 3), "t_parts": parts,
                        "error_code": int(e.code), "error_message": e.message})
            self._store(ctx, log, failed=True)
            e.params = dict(e.params, handover=log)
            raise
        log.update({"k": len(msgs.sent), "messages": msgs.sent, "t": round(self.clock() - t0, 3), "t_parts": parts,
                    "iota": round(float(iota), 5), "grasp_offset": round(float(delta_r), 4), "stamp": time.time()})
        for who, value in ((giver, 0.0), (receiver, delta_r)):
            try:
                ctx.memory.set("handover/grasp/%s" % who, round(float(value), 5))
            except Exception as e:
                self.log("warn", "handover: grasp offset of %s not stored: %s" % (who, e))
        self._store(ctx, log)
        return log

    @staticmethod
    def _grasp_offset(ctx, member):
        """m along the member's tool x axis from its tool point to the held object's centre
        (memory handover/grasp/<member>, written by the last handover; 0 = a centred grasp)."""
        try:
            v = ctx.memory.get("handover/grasp/%s" % member, 0.0)
            return float(v) if isinstance(v, (int, float)) else 0.0
        except Exception:
            return 0.0

    def _store(self, ctx, log, failed=False):
        try:
            n = len(ctx.memory.get("handover/log", {}) or {})
            ctx.memory.set("handover/log/%d" % n, log)
        except Exception as e:      # the memory is the core's; a failed write must not hide the result
            self.log("warn", "handover: log not stored in memory: %s" % e)
        ctx.local.setdefault("handovers", []).append(log)
        self.log("warn" if failed else "info", "handover %s %s -> %s: k=%s j=%s t=%.1f s iota=%s%s" % (
            log["variant"], log["giver"], log["receiver"], log.get("k"), log.get("j"), log.get("t", 0.0),
            log.get("iota"), (" FAILED: " + log.get("error_message", "")) if failed else ""))

    def _negotiate(self, ctx, call, fix, mob, info, cfg, shift, receiver_side):
        drive = localize = None
        if info[mob].get("mobile"):
            def drive(x, y, move):
                # the arm base moves with the base: the base target = base + (arm target - arm now)
                loc = call(mob, "loc")
                arm_now = _as_matrix(call(mob, "arm_base")["pose"])[:2, 3]
                bx, by = float(loc["x"]) + x - arm_now[0], float(loc["y"]) + y - arm_now[1]
                goal = {"x": bx, "y": by}
                if cfg["negotiation"] == "thesis":
                    goal["max_moves"] = 1   # the thesis takes the reached pose as the new fact, uncorrected
                try:
                    r = call(mob, "move_base", goal)
                    return {"base_target": [round(bx, 4), round(by, 4)], "base_reached": [r.get("x"), r.get("y")],
                            "odom_error": r.get("odom_error")}
                except RatsError as e:
                    if e.code in (ErrorCode.ABORTED_BY_CORE, ErrorCode.MEMBER_LOST, ErrorCode.TIMEOUT):
                        raise
                    self.log("warn", "handover negotiation: %s move_base failed (%s); the reached pose is the new fact"
                             % (mob, e.message))
                    out = {"base_target": [round(bx, 4), round(by, 4)], "error": e.message}
                    if e.code == ErrorCode.UNREACHABLE and cfg["negotiation"] == "thesis":
                        # the thesis' drive has no tolerance to miss (rats_youbot.base, thesis=True): its
                        # UNREACHABLE is the target check before anything moves - Rose cannot stand there
                        out["refused"] = e.message
                    return out

            def localize():
                return _as_matrix(call(mob, "arm_base")["pose"])
        try:
            return N.negotiate(_as_matrix(info[fix]["pose"]), _as_matrix(info[mob]["pose"]), drive, localize,
                               config={"rule": cfg["negotiation"], "tau": float(shift), "receiver": receiver_side,
                                       "standoff": float(cfg["standoff"]), "min_distance": float(cfg["min_distance"]),
                                       "reach_margin": float(cfg["reach_margin"]),
                                       "max_rounds": int(cfg["max_rounds"])},
                               log=lambda msg: self.log("info", "handover " + msg))
        except N.NegotiationFailed as e:
            raise RatsError(ErrorCode.NEGOTIATION_FAILED, "handover negotiation between %s and %s: %s" % (fix, mob, e.message),
                            {"j": e.rounds, "rounds": e.log})

    def _run(self, variant, call, giver, receiver, T, cfg, msgs, parts, delta, shift, notes=None):
        """The variant's sequence; returns (iota m, the receiver's grasp offset m). On a failure:
        both arms to a safe state (the giver keeps the object unless the receiver holds it), then
        the RatsError. The giver goes to its negotiated pose; the receiver's follows from the
        giver's planned (take, rendezvous) or reached (give) pose and its grasp offset ``delta``:
        opposed, ``shift`` along the giver's x towards the object's centre, ``insertion`` deeper."""
        so, step = float(cfg["standoff"]), float(cfg["step"])
        state = {"giver_open": False, "receiver_holds": False}
        lin = {"distance": so, "step": step, "frame": "map"}
        sign = 1.0 if delta >= 0 else -1.0

        def prep(agent, standoff, open_=False, dry_run=False):
            return call(agent, "handover_prepare", {"pose": T[agent].tolist(), "frame": "map", "standoff": standoff,
                                                    "step": step, "open": open_, "dry_run": dry_run})

        def receiver_pose(g_pose):
            """Where the giver's (planned or reached) pose puts the receiver's grasp."""
            r = N.opposed(_as_matrix(g_pose), sign * shift)
            r[:3, 3] += float(cfg["insertion"]) * r[:3, 2]
            return r

        def offset_after(g_pose, r_pose):
            """The receiver's grasp offset: its tool point to the object's centre along its x."""
            g, r = _as_matrix(g_pose), _as_matrix(r_pose)
            centre = g[:3, 3] + delta * g[:3, 0]
            return float(np.dot(centre - r[:3, 3], r[:3, 0]))

        def close_receiver():
            r = call(receiver, "gripper_close")
            if not r.get("holding"):
                raise RatsError(ErrorCode.HANDOVER_FAILED, "handover: the receiver %s closed on nothing (width %s m); "
                                "the giver %s keeps the object" % (receiver, r.get("width"), giver))
            state["receiver_holds"] = True
            return r

        def open_giver():
            assert state["receiver_holds"], "the giver never opens before the receiver holds"
            call(giver, "gripper_open")
            state["giver_open"] = True

        try:
            if variant == "give":
                A, B = giver, receiver
                ra = self._timed(parts, "move_A", prep, A, 0.0)
                msgs.send(A, B, "ack: in position")
                T[B] = receiver_pose(ra["pose"])
                self._timed(parts, "move_B", prep, B, so, True)
                rb = self._timed(parts, "near_B", call, B, "handover_approach", lin)
                self._timed(parts, "close_B", close_receiver)
                msgs.send(B, A, "ack: holding")
                self._timed(parts, "open_A", open_giver)
                msgs.send(A, B, "ack: released")
                self._timed(parts, "near_B_retreat", call, B, "handover_retreat", lin)
                msgs.send(B, A, "release: clear")
                g_pose, r_pose = ra["pose"], rb["pose"]
            else:
                A, B = receiver, giver
                plan_b = prep(B, so, dry_run=True)
                T[A] = receiver_pose(plan_b["pose"])
                if variant == "take":
                    ra = self._timed(parts, "move_A", prep, A, 0.0, True)
                    msgs.send(A, B, "request: ready for the object")
                    self._timed(parts, "move_B", prep, B, so)
                    rb = self._timed(parts, "near_B", call, B, "handover_approach", lin)
                    msgs.send(B, A, "ack: in position")
                else:   # rendezvous: both at once, the last stretch linear
                    share = rendezvous_shares(so, _stretch_effort(prep(A, so, dry_run=True)), _stretch_effort(plan_b),
                                              float(cfg["rendezvous_min_share"]))
                    if notes is not None:
                        notes["approach_shares"] = {A: round(share[0], 4), B: round(share[1], 4)}

                    def side(agent, open_, key, s):
                        self._timed(parts, "move_" + key, prep, agent, s, open_)
                        return self._timed(parts, "near_" + key, call, agent, "handover_approach", dict(lin, distance=s))
                    ra, rb = self._parallel(lambda: side(A, True, "A", share[0]), lambda: side(B, False, "B", share[1]))
                    msgs.send(A, B, "ack: in position")
                    msgs.send(B, A, "ack: in position")
                self._timed(parts, "close_A", close_receiver)
                msgs.send(A, B, "ack: holding")
                self._timed(parts, "open_B", open_giver)
                msgs.send(B, A, "ack: released")
                self._timed(parts, "near_A_retreat", call, A, "handover_retreat", lin)
                msgs.send(A, B, "release: clear")
                g_pose, r_pose = rb["pose"], ra["pose"]
            iota = self._iota(receiver_pose(g_pose), r_pose)
            self._timed(parts, "candle", self._parallel, lambda: call(giver, "candle"), lambda: call(receiver, "candle"))
            return iota, offset_after(g_pose, r_pose)
        except RatsError as e:
            if e.code in (ErrorCode.MEMBER_LOST, ErrorCode.ABORTED_BY_CORE):
                raise                   # the core puts every member into its safe state
            self._recover(call, giver, receiver, state, lin)
            if e.code == ErrorCode.HANDOVER_FAILED:
                raise
            blocked = (e.params or {}).get("reason") == "stalled"     # rats_youbot.arm.STALLED
            raise RatsError(ErrorCode.HANDOVER_FAILED, "handover %s %s -> %s failed: %s%s" % (
                variant, giver, receiver, e.message, BLOCKED_HINT if blocked else ""),
                {"cause_code": int(e.code), "blocked": blocked})

    @staticmethod
    def _iota(expected, reached):
        """Distance (m) between the receiver's reached grasp and the grasp the giver's reached pose
        implies, normal to the approach axis (a slide along it does not move the object)."""
        e, r = _as_matrix(expected), _as_matrix(reached)
        d = r[:3, 3] - e[:3, 3]
        z = e[:3, 2]
        return float(np.linalg.norm(d - np.dot(d, z) * z))

    def _recover(self, call, giver, receiver, state, lin):
        """Both arms safe after a failed transfer: who holds keeps holding (the giver unless it had
        already opened for a holding receiver); the other opens and retreats; both candle."""
        empty = receiver if not state["giver_open"] else giver
        for agent, action, params in ((empty, "gripper_open", {}), (empty, "handover_retreat", lin)):
            try:
                call(agent, action, params)
            except RatsError as e:
                self.log("warn", "handover recovery: %s %s failed: %s" % (agent, action, e.message))
        for agent in (giver, receiver):
            try:
                call(agent, "candle")
            except RatsError as e:
                self.log("error", "handover recovery: %s candle failed: %s" % (agent, e.message))


def _rosconsole(level, msg):
    try:
        import rospy
        {"info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}.get(level, rospy.loginfo)(msg)
    except Exception:   # no ROS (unit tests)
        pass


def _ros_config():
    """The core's private params (read at each handover, so `rosparam set` takes effect)."""
    try:
        import rospy
        if not rospy.core.is_initialized():
            return {}
        out = {}
        for key, name in (("negotiation", "~negotiation"), ("tau", "~handover_tau"), ("insertion", "~handover_insertion"),
                          ("standoff", "~handover_standoff"), ("min_distance", "~handover_min_distance"),
                          ("reach_margin", "~handover_reach_margin")):
            if rospy.has_param(name):
                out[key] = rospy.get_param(name)
        return out
    except Exception:
        return {}


def register():
    """Make the youBot handover the core's ``handover`` step (rats_youbot.handover_core calls it)."""
    step = YoubotHandover(config=_ros_config)
    set_handover(step, required_actions=REQUIRED_ACTIONS)
    return step
