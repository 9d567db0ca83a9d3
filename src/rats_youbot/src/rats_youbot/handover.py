"""The youBot handover's core step (SPEC §8, §10; issue 10): the core's ``handover`` task step
with the thesis' three variants (figure 22), run with the arm members' handover actions
(:mod:`rats_youbot.handover_actions`) and their arm actions.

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

The receiver aims into the free part of the object the giver's grasp leaves, and the giver never
opens before the receiver's close passed its check (:mod:`rats_youbot.handover_grasp`; the
thesis rule, ``receiver_grasp: thesis``: T_τ and ``holding``); a failed check is answered by
``regrasp_attempts`` regrasps (open, retreat, re-aim, approach, close) with the giver holding; a
receiver whose last check failed opens, retreats, and the task fails with HANDOVER_FAILED (class
3) while the giver keeps the object (both arms end in candle). The log's ``grasp`` holds every
attempt. Each handover logs ``{variant, k, j, t, t_parts, iota, ...}``
in the task result (``handovers``), in memory under ``handover/log/<n>`` and on rosconsole: k
counted from the messages actually sent, j = negotiation rounds, t and t_parts in seconds (wall;
t_parts: SPEC §8's terms, ``near_X`` X's linear approach and ``near_X_retreat`` its retreat),
iota (m) = the object's displacement by the transfer from the robots' own sensing: the distance
between the receiver's grasp (its reached tool pose) and where the giver's reached tool pose puts
the grasp (the opposed frame with T_τ).

Configuration: :data:`HANDOVER_DEFAULTS`, declared in ``config/handover.yaml``, each key one
parameter under one name: the core's private ``~handover/<key>``
(:func:`rats_youbot.ros_io.handover.core_config`, read at each handover), overridden by the memory
entry ``handover/config`` (a mapping of the same keys); the table is in the package README. The
negotiation takes its defaults of the keys it shares from there (``negotiation`` is its ``rule``).
"""
import math
import threading
import time

import numpy as np

from rats import RatsError
from rats.handover import set_handover
from rats_msgs.error_codes import ErrorCode
from ros_helpers import params

from rats_youbot import negotiation as N
from rats_youbot.handover_grasp import ReceiverGrasp

REQUIRED_ACTIONS = ("arm_base", "handover_prepare", "handover_approach", "handover_retreat", "gripper_open",
                    "gripper_close", "candle")
K_EXPECTED = {"give": 4, "take": 5, "rendezvous": 5}
# an arm that stalls short of its handover target is blocked by something it was not told of: in lab_sim
# (the thesis pipeline) Rose's localization put her 24 cm from where she was - her base had slid into
# Dummy's table on the y axis - and Dummy's arm ran into hers
BLOCKED_HINT = (" - blocked on the way: the arms or the object met, most likely because the mobile arm is not "
                "where its localization puts it")

# config/handover.yaml: every key, its unit (rats_core's ~handover/<key>, memory handover/config)
HANDOVER_DEFAULTS = params.declared("rats_youbot", "handover", namespace="handover/")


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
        self.log = log or _no_log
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
        if c["receiver_grasp"] not in ("aimed", "thesis"):
            raise RatsError(ErrorCode.SCHEMA, "handover: receiver_grasp must be aimed or thesis, not %r" % (c["receiver_grasp"],))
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
        grasp = ReceiverGrasp(cfg, delta, *self._held_object(ctx, giver, info[giver]), log=self.log)
        shift = abs(grasp.aim.shift)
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
        log["grasp"] = grasp.record
        msgs = Messages(ctx, self.clock, self.log)
        parts = {"negotiation": t_neg}
        try:
            iota, delta_r = self._run(variant, call, giver, receiver, T, cfg, msgs, parts, delta, grasp, log)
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
        if grasp.path:
            try:
                ctx.memory.set(grasp.path + "/held_by", receiver)
            except Exception as e:
                self.log("warn", "handover: %s/held_by not stored: %s" % (grasp.path, e))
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

    @staticmethod
    def _held_object(ctx, member, info):
        """(memory path, declared size [l, w, h] m) of what ``member`` holds: the path its ``arm_base``
        names (``object``, the pickup's), else the memory's ``objects/<name>`` whose ``held_by`` is
        the member; the size from ``<path>/size``. (path or None, None) when unknown."""
        path = info.get("object")
        try:
            if not path:
                objs = ctx.memory.get("objects", {}) or {}
                held = sorted(n for n, o in objs.items() if isinstance(o, dict) and o.get("held_by") == member)
                path = "objects/" + held[0] if len(held) == 1 else None
            size = ctx.memory.get(path + "/size", None) if path else None
        except Exception:
            return path, None
        ok = isinstance(size, list) and len(size) == 3 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 for v in size)
        return path, [float(v) for v in size] if ok else None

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

    def _run(self, variant, call, giver, receiver, T, cfg, msgs, parts, delta, grasp, notes=None):
        """The variant's sequence (:class:`_Transfer`); returns (iota m, the receiver's grasp offset
        m). On a failure: both arms to a safe state (the giver keeps the object unless the receiver
        holds it), then the RatsError."""
        return _Transfer(self, call, giver, receiver, T, cfg, msgs, parts, delta, grasp, notes).run(variant)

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
        already opened for a holding receiver); the other opens and retreats (unless a regrasp had
        just backed it off); both candle."""
        empty = receiver if not state["giver_open"] else giver
        steps = [(empty, "gripper_open", {})]
        if not (empty == receiver and state.get("receiver_clear")):
            steps.append((empty, "handover_retreat", lin))
        for agent, action, params in steps:
            try:
                call(agent, action, params)
            except RatsError as e:
                self.log("warn", "handover recovery: %s %s failed: %s" % (agent, action, e.message))
        for agent in (giver, receiver):
            try:
                call(agent, "candle")
            except RatsError as e:
                self.log("error", "handover recovery: %s candle failed: %s" % (agent, e.message))


class _Transfer:
    """One handover's transfer after the negotiation: the variant's member calls and coordination
    messages, and what a recovery needs to know. The giver goes to its negotiated pose ``T[giver]``;
    the receiver's follows from the giver's planned (take, rendezvous) or reached (give, and every
    regrasp) pose and the receiver's aim (``grasp``, :class:`rats_youbot.handover_grasp.ReceiverGrasp`):
    opposed, ``grasp.aim.shift`` along the giver's x, ``insertion`` deeper. Each variant returns (the
    giver's reached pose, the receiver's)."""

    def __init__(self, step, call, giver, receiver, T, cfg, msgs, parts, delta, grasp, notes):
        self.step, self.call, self.giver, self.receiver, self.T = step, call, giver, receiver, T
        self.cfg, self.msgs, self.parts, self.delta, self.grasp, self.notes = cfg, msgs, parts, delta, grasp, notes
        self.so, self.stride = float(cfg["standoff"]), float(cfg["step"])
        self.lin = {"distance": self.so, "step": self.stride, "frame": "map"}
        self.state = {"giver_open": False, "receiver_holds": False, "receiver_clear": False}

    def run(self, variant):
        g, r = self.giver, self.receiver
        try:
            g_pose, r_pose = {"give": self.give, "take": self.take, "rendezvous": self.rendezvous}[variant]()
            iota = self.step._iota(self.receiver_pose(g_pose), r_pose)
            self.timed("candle", self.step._parallel, lambda: self.call(g, "candle"), lambda: self.call(r, "candle"))
            return iota, self.offset_after(g_pose, r_pose)
        except RatsError as e:
            if e.code in (ErrorCode.MEMBER_LOST, ErrorCode.ABORTED_BY_CORE):
                raise                   # the core puts every member into its safe state
            self.step._recover(self.call, g, r, self.state, self.lin)
            if e.code == ErrorCode.HANDOVER_FAILED:
                raise
            blocked = (e.params or {}).get("reason") == "stalled"     # rats_youbot.arm.STALLED
            raise RatsError(ErrorCode.HANDOVER_FAILED, "handover %s %s -> %s failed: %s%s" % (
                variant, g, r, e.message, BLOCKED_HINT if blocked else ""),
                {"cause_code": int(e.code), "blocked": blocked})

    # -- the parts of every variant ----------------------------------------------------------------
    def timed(self, name, fn, *a):
        return self.step._timed(self.parts, name, fn, *a)

    def prep(self, agent, standoff, open_=False, dry_run=False):
        return self.call(agent, "handover_prepare", {"pose": self.T[agent].tolist(), "frame": "map",
                                                     "standoff": standoff, "step": self.stride, "open": open_,
                                                     "dry_run": dry_run})

    def receiver_pose(self, g_pose):
        """Where the giver's (planned or reached) pose puts the receiver's grasp."""
        r = N.opposed(_as_matrix(g_pose), self.grasp.aim.shift)
        r[:3, 3] += float(self.cfg["insertion"]) * r[:3, 2]
        return r

    def offset_after(self, g_pose, r_pose):
        """The receiver's grasp offset: its tool point to the object's centre along its x."""
        g, r = _as_matrix(g_pose), _as_matrix(r_pose)
        centre = g[:3, 3] + self.delta * g[:3, 0]
        return float(np.dot(centre - r[:3, 3], r[:3, 0]))

    def close_receiver(self, key, g_pose):
        """The receiver closes and its grasp is checked before the giver may open; a failed check
        with attempts left: :meth:`regrasp`, the giver still holding. Returns the receiver's reached
        pose after a regrasp, else None. HANDOVER_FAILED when the last check fails."""
        r_pose = None
        for attempt in range(1, self.grasp.retries + 2):
            closed = self.timed("close_" + key, self.call, self.receiver, "gripper_close")
            chk = self.grasp.check(closed)
            if chk.ok:
                self.state["receiver_holds"] = True
                return r_pose
            if attempt > self.grasp.retries:
                break
            r_pose = self.timed("regrasp_" + key, self.regrasp, g_pose, chk.kind)
        raise RatsError(ErrorCode.HANDOVER_FAILED, "handover: the receiver %s %s%s; the giver %s keeps the object" % (
            self.receiver, chk.why, " (attempt %d)" % attempt if attempt > 1 else "", self.giver))

    def regrasp(self, g_pose, kind):
        """After a failed check: the receiver opens, backs off the stand-off, re-aims (the first
        re-aim its arm reaches, :meth:`ReceiverGrasp.next_aims`), approaches again; its reached pose."""
        R = self.receiver
        self.call(R, "gripper_open")
        self.call(R, "handover_retreat", self.lin)
        self.state["receiver_clear"] = True
        why = []
        for a in self.grasp.next_aims(kind):
            self.grasp.aim = a
            self.T[R] = self.receiver_pose(g_pose)
            try:
                self.prep(R, self.so)
                break
            except RatsError as e:
                if e.code != ErrorCode.UNREACHABLE:
                    raise
                why.append("%+.1f mm: %s" % (1e3 * a.shift, e.message))
                self.step.log("warn", "handover regrasp: %s cannot reach the re-aim %+.1f mm: %s" % (R, 1e3 * a.shift, e.message))
        else:
            raise RatsError(ErrorCode.HANDOVER_FAILED, "handover: the receiver %s reaches no re-aimed grasp (%s); the "
                            "giver %s keeps the object" % (R, "; ".join(why), self.giver))
        out = self.call(R, "handover_approach", self.lin)
        self.state["receiver_clear"] = False
        return out["pose"]

    def open_giver(self):
        assert self.state["receiver_holds"], "the giver never opens before the receiver holds"
        self.call(self.giver, "gripper_open")
        self.state["giver_open"] = True

    # -- the variants ----------------------------------------------------------------------------
    def give(self):
        """A = the giver to the pose, B = the receiver approaches, closes, and retreats once A opened."""
        A, B, send = self.giver, self.receiver, self.msgs.send
        ra = self.timed("move_A", self.prep, A, 0.0)
        send(A, B, "ack: in position")
        self.T[B] = self.receiver_pose(ra["pose"])
        self.timed("move_B", self.prep, B, self.so, True)
        rb = self.timed("near_B", self.call, B, "handover_approach", self.lin)
        return ra["pose"], self.release("B", "A", ra["pose"]) or rb["pose"]

    def take(self):
        """A = the receiver opened to the pose, B = the giver brings the object."""
        A, B, send = self.receiver, self.giver, self.msgs.send
        self.plan_receiver()
        ra = self.timed("move_A", self.prep, A, 0.0, True)
        send(A, B, "request: ready for the object")
        self.timed("move_B", self.prep, B, self.so)
        rb = self.timed("near_B", self.call, B, "handover_approach", self.lin)
        send(B, A, "ack: in position")
        return rb["pose"], self.release("A", "B", rb["pose"]) or ra["pose"]

    def rendezvous(self):
        """A = the receiver (opened) and B = the giver at once, each approaching its share."""
        A, B, send = self.receiver, self.giver, self.msgs.send
        plan_b = self.plan_receiver()
        share = rendezvous_shares(self.so, _stretch_effort(self.prep(A, self.so, dry_run=True)),
                                  _stretch_effort(plan_b), float(self.cfg["rendezvous_min_share"]))
        if self.notes is not None:
            self.notes["approach_shares"] = {A: round(share[0], 4), B: round(share[1], 4)}

        def side(agent, open_, key, s):
            self.timed("move_" + key, self.prep, agent, s, open_)
            return self.timed("near_" + key, self.call, agent, "handover_approach", dict(self.lin, distance=s))
        ra, rb = self.step._parallel(lambda: side(A, True, "A", share[0]), lambda: side(B, False, "B", share[1]))
        send(A, B, "ack: in position")
        send(B, A, "ack: in position")
        return rb["pose"], self.release("A", "B", rb["pose"]) or ra["pose"]

    def plan_receiver(self):
        """take, rendezvous: the receiver's pose from the giver's planned one (a dry run); the plan."""
        plan_b = self.prep(self.giver, self.so, dry_run=True)
        self.T[self.receiver] = self.receiver_pose(plan_b["pose"])
        return plan_b

    def release(self, r_key, g_key, g_pose):
        """Every variant's end once both are in position: the receiver (``r_key``: A or B) closes,
        the giver (reached pose ``g_pose``) opens once the receiver's grasp passed its check, the
        receiver retreats - with the messages between. The receiver's pose after a regrasp, else None."""
        r, g, send = self.receiver, self.giver, self.msgs.send
        r_pose = self.close_receiver(r_key, g_pose)
        send(r, g, "ack: holding")
        self.timed("open_" + g_key, self.open_giver)
        send(g, r, "ack: released")
        self.timed("near_%s_retreat" % r_key, self.call, r, "handover_retreat", self.lin)
        send(r, g, "release: clear")
        return r_pose


def _no_log(level, msg):
    """The step's log without ROS (unit tests); the core's is rosconsole (rats_youbot.handover_core)."""


def register(config=None, log=None):
    """Make the youBot handover the core's ``handover`` step (rats_youbot.handover_core calls it
    with the core's ~params and rosconsole); ``config``, ``log``: :class:`YoubotHandover`'s."""
    step = YoubotHandover(config=config, log=log)
    set_handover(step, required_actions=REQUIRED_ACTIONS)
    return step
