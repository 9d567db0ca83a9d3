"""RATSCore logic (SPEC §4, §10), no ROS: registry, liveness, task runs, contract net.

:class:`Core` is driven by the ROS node (:mod:`rats.ros_io.core_node`) and by unit tests alike; it
talks to members only through two injected functions:

* ``send(agent, action, params, timeout, cancel_event) -> result params`` (raises RatsError),
* ``bid(agent, action, params) -> float`` (raises RatsError),

and uses a wall clock ``clock()`` (monotonic seconds) for heartbeats.
"""
import copy
import threading
import time
import uuid

import jsonschema

from rats_msgs.error_codes import ErrorCode

from rats import names
from rats.action import Context
from rats.contract_net import contract
from rats.errors import RatsError
from rats.handover import get_handover, required_actions
from rats.memory import MemoryStore
from rats.task import Handover, _AnyEvent, load_task_text

REGISTRATION_SCHEMA = {
    "type": "object",
    "required": ["member_id"],
    "properties": {
        "member_id": {"type": "string", "pattern": names.ID_RE.pattern, "maxLength": 64},
        "check_only": {"type": "boolean"},
        "actions": {"type": "array", "items": {
            "type": "object", "required": ["id"],
            "properties": {"id": {"type": "string", "pattern": names.ID_RE.pattern},
                           "description": {"type": "string"}, "schema": {"type": "object"}}}},
        "tasks": {"type": "array", "items": {"type": "object", "required": ["id"]}},
        "pid": {"type": "integer"},
        "host": {"type": "string"},
        "state": {"enum": ["busy", "safe", "idle"]},
    },
}
_REG_VALIDATOR = jsonschema.Draft202012Validator(REGISTRATION_SCHEMA)


def new_epoch():
    return "%d-%s" % (int(time.time()), uuid.uuid4().hex[:8])


class Core:
    """Registry + memory + task execution. Thread-safe."""

    def __init__(self, memory=None, send=None, bid=None, clock=time.monotonic, lost_after=names.LOST_AFTER_S,
                 bid_timeout=2.0, node_alive=None, log=None, progress=None):
        self.memory = memory if memory is not None else MemoryStore()
        self.send = send
        self.bid = bid
        self.clock = clock
        self.lost_after = lost_after
        self.bid_timeout = bid_timeout
        self.node_alive = node_alive or (lambda member_id: True)
        self.log = log or (lambda level, msg: None)
        self.progress = progress or (lambda event: None)
        self.epoch = new_epoch()
        self.members = {}          # id -> entry
        self.busy = {}             # id -> number of running steps
        self._lock = threading.RLock()
        self._runs = 0
        self._active = {}          # run id -> {"members", "abort" (Event), "lost" (member, why) or None}

    # ---- registry ---------------------------------------------------------------------------
    def register(self, member_id, payload):
        """(error_code, message). ``payload`` is the decoded Register json."""
        if not isinstance(payload, dict):
            return ErrorCode.SCHEMA, "registration json must be an object"
        payload = dict(payload)
        payload.setdefault("member_id", member_id)
        errors = sorted(_REG_VALIDATOR.iter_errors(payload), key=lambda e: list(map(str, e.path)))
        if errors:
            return ErrorCode.SCHEMA, "registration: %s at /%s" % (errors[0].message, "/".join(map(str, errors[0].path)))
        if payload["member_id"] != member_id:
            return ErrorCode.SCHEMA, "registration: member_id %r != %r" % (payload["member_id"], member_id)
        with self._lock:
            old = self.members.get(member_id)
            if payload.get("check_only"):
                if old and self.alive(member_id) and self.node_alive(member_id):
                    return ErrorCode.BUSY, "member id %r is registered and alive (pid %s on %s)" % (
                        member_id, old.get("pid"), old.get("host"))
                return ErrorCode.OK, "id %r is free" % member_id
            # a member that registers again from another process while its entry is still here was
            # not shut down cleanly (a clean exit unregisters): its predecessor died, its hardware
            # is in whatever state the crash left it
            restarted = bool(old) and (old.get("pid"), old.get("host")) != (payload.get("pid"), payload.get("host", ""))
            now = self.clock()
            self.members[member_id] = {
                "member_id": member_id,
                "actions": {a["id"]: {"description": a.get("description", ""), "schema": a.get("schema", {})}
                            for a in payload.get("actions", [])},
                "tasks": {t["id"]: {"description": t.get("description", "")} for t in payload.get("tasks", [])},
                "pid": payload.get("pid"), "host": payload.get("host", ""),
                "registered": now, "last_heartbeat": now, "lost": False,
                # the member's own state when it says it (a reconnect may find it busy), else idle
                "state": payload.get("state", "idle"),
            }
        self.log("info", "member %s registered (%d actions)%s" % (
            member_id, len(payload.get("actions", [])), " again" if old else ""))
        self.progress({"event": "registered", "member": member_id})
        if restarted:
            self._abort_runs_with(member_id, "it was restarted (its previous process vanished)")
            threading.Thread(target=self.make_safe, args=([member_id], "%s was restarted" % member_id),
                             daemon=True, name="rats-core-safe").start()
        return ErrorCode.OK, ""

    def _abort_runs_with(self, member_id, why):
        """Abort every running task that involves ``member_id`` (MEMBER_LOST): SPEC §4, the core
        aborts the whole task when a member stops answering — whichever step runs."""
        with self._lock:
            runs = [r for r in self._active.values() if member_id in r["members"] and r["lost"] is None]
            for r in runs:
                r["lost"] = (member_id, why)
        for r in runs:
            r["abort"].set()
        return len(runs)

    def unregister(self, member_id):
        with self._lock:
            if member_id not in self.members:
                return ErrorCode.UNKNOWN_ACTION, "member %r is not registered" % member_id
            busy = self.busy.get(member_id, 0)
            del self.members[member_id]
        self.log("info", "member %s unregistered%s; removed from planning" % (
            member_id, " while running a step (it finishes it)" if busy else ""))
        self.progress({"event": "unregistered", "member": member_id})
        return ErrorCode.OK, ""

    def heartbeat(self, member_id, state="", epoch=""):
        with self._lock:
            m = self.members.get(member_id)
            if m is None:
                return False
            m["last_heartbeat"] = self.clock()
            m["state"] = state or m["state"]
            if m["lost"]:
                m["lost"] = False
                self.log("info", "member %s is back" % member_id)
            return True

    def alive(self, member_id):
        with self._lock:
            m = self.members.get(member_id)
            return bool(m) and self.clock() - m["last_heartbeat"] < self.lost_after

    def check_lost(self):
        """Mark members silent for lost_after as lost; returns the newly lost ids."""
        newly = []
        with self._lock:
            for mid, m in self.members.items():
                if not m["lost"] and self.clock() - m["last_heartbeat"] >= self.lost_after:
                    m["lost"] = True
                    newly.append(mid)
        for mid in newly:
            self.log("warn", "member %s lost (no heartbeat for %.0f s)" % (mid, self.lost_after))
            self.progress({"event": "lost", "member": mid})
            self._abort_runs_with(mid, "no heartbeat for %.0f s" % self.lost_after)
        return newly

    def candidates(self, action_id):
        with self._lock:
            return sorted(mid for mid, m in self.members.items()
                          if action_id in m["actions"] or action_id in m["tasks"]) 

    def registry(self):
        with self._lock:
            out = {}
            for mid, m in self.members.items():
                e = copy.deepcopy(m)
                e["alive"] = self.clock() - m["last_heartbeat"] < self.lost_after
                e["busy"] = self.busy.get(mid, 0) > 0
                e["silent_s"] = round(self.clock() - m["last_heartbeat"], 3)
                del e["registered"], e["last_heartbeat"]
                out[mid] = e
            return out

    # ---- tasks ------------------------------------------------------------------------------
    def check_task(self, task):
        """RatsError(UNKNOWN_ACTION) naming the first step whose agent/action is not registered."""
        for node in task.steps():
            if isinstance(node, Handover):
                for who in (node.giver, node.receiver):
                    if who not in self.members:
                        raise RatsError(ErrorCode.UNKNOWN_ACTION, "task file: %s: handover member %r is not registered"
                                        % (node.label(), who))
                    missing = [a for a in required_actions() if a not in self.members[who]["actions"]]
                    if missing:
                        raise RatsError(ErrorCode.UNKNOWN_ACTION, "task file: %s: handover member %r lacks %s"
                                        % (node.label(), who, ", ".join(missing)))
                continue
            if node.agent == "any":
                if not self.candidates(node.action):
                    raise RatsError(ErrorCode.UNKNOWN_ACTION, "task file: %s: no registered member offers %r"
                                    % (node.label(), node.action))
                continue
            m = self.members.get(node.agent)
            if m is None:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "task file: %s: member %r is not registered"
                                % (node.label(), node.agent))
            if node.action not in m["actions"] and node.action not in m["tasks"]:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "task file: %s: member %r has no action %r (has: %s)"
                                % (node.label(), node.agent, node.action, ", ".join(sorted(m["actions"]))))

    def load_task(self, text):
        task = load_task_text(text)
        self.check_task(task)
        return task

    def run_task_text(self, text, feedback_cb=None, cancel_event=None):
        """Load, validate and run a task file's content; returns the task result params."""
        task = self.load_task(text)
        return self.run_task(task, feedback_cb, cancel_event)

    def run_task(self, task, feedback_cb=None, cancel_event=None):
        with self._lock:
            self._runs += 1
            run_id = "%s-%d" % (task.id, self._runs)
        involved = set()
        for node in task.steps():
            if isinstance(node, Handover):
                involved |= {node.giver, node.receiver}
            elif node.agent == "any":
                involved |= set(self.candidates(node.action))
            else:
                involved.add(node.agent)
        abort = threading.Event()      # set when an involved member is lost or restarted
        run = {"members": involved, "abort": abort, "lost": None}
        cancel = _AnyEvent(abort, cancel_event) if cancel_event is not None else abort
        ctx = Context({}, self.memory, feedback_cb=feedback_cb, cancel_event=cancel,
                      caller=lambda a, act, p, t, c: self.dispatch(a, act, p, t, c, run_id),
                      agent_id=names.CORE_NODE, action_id=task.id, goal_id=run_id,
                      handover=lambda c, g, r, v, t: get_handover()(c, g, r, v, t))
        ctx.local["steps_total"] = len(task.steps())
        self.progress({"event": "task_start", "task": task.id, "run": run_id, "steps": len(task.steps()),
                       "members": sorted(involved)})
        self.log("info", "task %s started (%d steps)" % (run_id, len(task.steps())))
        with self._lock:
            self._active[run_id] = run
        try:
            try:
                result = task.execute(ctx)
            finally:
                with self._lock:
                    self._active.pop(run_id, None)
            if run["lost"] is not None:   # the task got through despite the loss: it still aborts
                raise RatsError(ErrorCode.ABORTED_BY_CORE, "task canceled")
        except RatsError as e:
            if run["lost"] is not None and e.code != ErrorCode.MEMBER_LOST:
                lost, why = run["lost"]
                e = RatsError(ErrorCode.MEMBER_LOST, "member %s lost during task %s: %s (the step then ended: %s)"
                              % (lost, run_id, why, e.message), {"lost_member": lost})
            self.progress({"event": "task_end", "task": task.id, "run": run_id, "error_code": int(e.code),
                           "error_message": e.message, "members": sorted(involved)})
            self.log("error", "task %s aborted: %s" % (run_id, e))
            if e.code in (ErrorCode.MEMBER_LOST, ErrorCode.TIMEOUT, ErrorCode.ABORTED_BY_CORE):
                lost = e.params.get("lost_member") if isinstance(e.params, dict) else None
                self.make_safe(involved - {lost}, "task %s aborted: %s" % (run_id, e.message))
            raise e
        self.progress({"event": "task_end", "task": task.id, "run": run_id, "error_code": 0,
                       "members": sorted(involved)})
        self.log("info", "task %s succeeded" % run_id)
        return result

    def make_safe(self, members, why):
        """Tell ``members`` to go to their safe state (built-in ``safe`` action), in parallel."""
        members = sorted(m for m in members if m and self.alive(m))
        if not members or self.send is None:
            return []
        self.log("warn", "telling %s to go safe (%s)" % (", ".join(members), why))

        def one(m):
            try:
                self.send(m, "safe", {}, 10.0, None)
            except RatsError as e:
                self.log("warn", "%s did not go safe: %s" % (m, e.message))

        threads = [threading.Thread(target=one, args=(m,), daemon=True) for m in members]
        for t in threads:
            t.start()
        for t in threads:
            t.join(12.0)
        return members

    def dispatch(self, agent, action, params, timeout, ctx, run_id=""):
        """Run one step on a member (contract net for agent 'any'), watching its heartbeat."""
        award_info = None
        if agent == "any":
            cands = [m for m in self.candidates(action) if self.alive(m)]
            if not cands:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "no live member offers %r" % action)
            if self.bid is None:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "contract net unavailable (no bid function)")
            agent, cost, bids = contract(cands, lambda m: self.bid(m, action, params), self.bid_timeout)
            award_info = {"winner": agent, "cost": cost,
                          "bids": {m: (c if not isinstance(c, Exception) else getattr(c, "message", str(c)))
                                   for m, c in bids.items()}}
            self.log("info", "contract net for %s: %s wins at %.3f (bids: %s)" % (action, agent, cost, award_info["bids"]))
            self.progress({"event": "award", "run": run_id, "action": action, **award_info})
        with self._lock:
            m = self.members.get(agent)
            if m is None:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "member %r is not registered" % agent)
            if action not in m["actions"] and action not in m["tasks"]:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "member %r has no action %r" % (agent, action))
        if not self.alive(agent):
            raise RatsError(ErrorCode.MEMBER_LOST, "member %s is lost (no heartbeat)" % agent, {"lost_member": agent})
        self.progress({"event": "step_start", "run": run_id, "agent": agent, "action": action})
        if ctx is not None:
            ctx.feedback(ctx.local.get("steps_done", 0) / max(1, ctx.local.get("steps_total", 1)),
                         "step %s/%s started" % (agent, action), agent=agent, action=action)
        cancel = threading.Event()
        box = {}
        done = threading.Event()

        def worker():
            try:
                box["result"] = self.send(agent, action, params, timeout, cancel)
            except RatsError as e:
                box["error"] = e
            except Exception as e:
                box["error"] = RatsError(ErrorCode.HARDWARE, "%s: %s" % (type(e).__name__, e))
            finally:
                done.set()

        with self._lock:
            self.busy[agent] = self.busy.get(agent, 0) + 1
        try:
            threading.Thread(target=worker, daemon=True).start()
            while not done.wait(0.1):
                if ctx is not None and ctx.cancel_requested():
                    cancel.set()
                if not self.alive(agent) and agent in self.members:
                    cancel.set()
                    self.progress({"event": "step_end", "run": run_id, "agent": agent, "action": action,
                                   "error_code": int(ErrorCode.MEMBER_LOST)})
                    raise RatsError(ErrorCode.MEMBER_LOST, "member %s stopped answering (no heartbeat for %.0f s)"
                                    % (agent, self.lost_after), {"lost_member": agent})
        finally:
            with self._lock:
                self.busy[agent] -= 1
        if "error" in box:
            e = box["error"]
            if e.code != ErrorCode.MEMBER_LOST and not self.node_alive(agent):
                # died before its heartbeat went silent (e.g. while the core connected to it): the
                # transport's error must not hide the loss, which makes the others go safe
                e = RatsError(ErrorCode.MEMBER_LOST, "member %s died during the step (%s)" % (agent, e.message),
                              {"lost_member": agent})
            self.progress({"event": "step_end", "run": run_id, "agent": agent, "action": action,
                           "error_code": int(e.code), "error_message": e.message})
            raise e
        self.progress({"event": "step_end", "run": run_id, "agent": agent, "action": action, "error_code": 0})
        if ctx is not None:
            ctx.local["steps_done"] = ctx.local.get("steps_done", 0) + 1
            ctx.feedback(ctx.local["steps_done"] / max(1, ctx.local.get("steps_total", 1)),
                         "step %s/%s done" % (agent, action), agent=agent, action=action)
        result = box.get("result", {})
        if award_info is not None and ctx is not None:
            ctx.local.setdefault("awards", []).append({"action": action, **award_info})
        return result
