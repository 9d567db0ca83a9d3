"""Member: the base of every agent node (SPEC §4).

:class:`Member` is plain Python (unit tests use it without a master): it owns the actions,
turns a goal string into a result envelope (:meth:`Member.handle_goal`) and a bid string into a
cost (:meth:`Member.handle_cost`). Its ROS side is :func:`rats.ros_io.member_runtime.run_member`
(the duplicate-id check, the action server, the bid service, registration, heartbeats and the
``safe_state()`` hook after a finished action when the core is gone, and after inactivity).
"""
import os
import socket
import sys
import threading
import time
import traceback

from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode

from rats import names
from rats.action import Action, estimate, invoke
from rats.errors import RatsError
from rats.memory import UnavailableMemory
from rats.protocol import encode, error_result, parse_message


class SafeAction(Action):
    """Built-in on every member: go to the safe state now (the core sends it to the others
    when it aborts a task)."""
    id = "safe"
    description = "go to the member's safe state (safe_state hook)"
    schema = {"type": "object"}

    def cost(self, ctx):
        return 0.0

    def execute(self, ctx):
        self.member.safe_state()
        return {}


class Member:
    """Base class of every RATS agent. ``member_id`` is the ROS node name.

    ``actions``: Action instances (Task instances count as actions; pass them in ``tasks`` to
    register them as tasks). Override :meth:`safe_state` for actuators.
    """

    def __init__(self, member_id, actions=(), tasks=()):
        if not isinstance(member_id, str) or not names.ID_RE.match(member_id) or len(member_id) > 64:
            raise ValueError("member id %r must match [a-z][a-z0-9_]* (it is the ROS node name)" % (member_id,))
        self.id = member_id
        self.actions = {}
        self.task_ids = set()
        self.memory = UnavailableMemory()
        self.caller = None            # set by the runtime: (agent, action, params, timeout, ctx) -> dict
        self.log = _StderrLog()
        self._locks = {}
        self._locks_guard = threading.Lock()
        self._active = 0
        self._active_lock = threading.Lock()
        self.last_activity = time.monotonic()
        self.add_action(SafeAction(self))
        for a in actions:
            self.add_action(a)
        for t in tasks:
            self.add_action(t, task=True)

    # ---- for subclasses ---------------------------------------------------------------------
    def safe_state(self):
        """Hook: bring actuators to their safe state (SPEC §10). Default: nothing to do."""

    def on_start(self):
        """Hook: called by run_member after rospy.init_node, before the action server starts
        (read ~params, create subscribers/tf listeners here). Default: nothing."""

    def lock(self, name):
        """The member-wide lock of a resource (``with self.lock("arm"): ...``)."""
        with self._locks_guard:
            lk = self._locks.get(name)
            if lk is None:
                lk = self._locks[name] = threading.Lock()
            return lk

    def add_action(self, action, task=False):
        if not isinstance(action, Action) or not isinstance(action.id, str) or not names.ID_RE.match(action.id):
            raise ValueError("%r is not an Action with an id matching [a-z][a-z0-9_]*" % (action,))
        if action.id in self.actions and not isinstance(self.actions[action.id], SafeAction):
            raise ValueError("member %s: duplicate action id %r" % (self.id, action.id))
        if getattr(action, "member", None) is None:
            action.member = self
        action.validator()  # fail early on a bad schema
        self.actions[action.id] = action
        if task:
            self.task_ids.add(action.id)

    # ---- framework --------------------------------------------------------------------------
    @property
    def busy(self):
        return self._active > 0

    def describe(self):
        """The registration payload (rats_msgs/Register json)."""
        acts = [a.describe() for k, a in sorted(self.actions.items()) if k not in self.task_ids]
        tasks = [a.describe() for k, a in sorted(self.actions.items()) if k in self.task_ids]
        return {"member_id": self.id, "actions": acts, "tasks": tasks, "pid": os.getpid(),
                "host": socket.gethostname()}

    def _call(self, agent, action, params, timeout, ctx):
        if agent in (None, "", self.id) and action in self.actions:
            return self.run_local(action, params, ctx)
        if self.caller is None:
            raise RatsError(ErrorCode.UNKNOWN_ACTION, "%s cannot reach member %r (no ROS runtime)" % (self.id, agent))
        return self.caller(agent, action, params, timeout, ctx)

    def run_local(self, action_id, params, parent_ctx=None):
        """Run one of this member's own actions in this thread (tasks of a member use it)."""
        action = self.actions.get(action_id)
        if action is None:
            raise RatsError(ErrorCode.UNKNOWN_ACTION, "member %s has no action %r" % (self.id, action_id))
        kw = {}
        if parent_ctx is not None:
            kw = dict(feedback_cb=parent_ctx._feedback_cb, cancel_event=parent_ctx.cancel_event,
                      goal_id=parent_ctx.goal_id)
        return invoke(action, params, self.memory, logger=self.log.error, caller=self._call,
                      agent_id=self.id, member=self, **kw)

    def handle_goal(self, text, feedback_cb=None, cancel_event=None, goal_id=""):
        """Goal string → result envelope dict. Never raises (the member is an error boundary)."""
        agent_id, action_id = self.id, "unknown"
        with self._active_lock:
            self._active += 1
        try:
            goal = parse_message(text)
            h = goal["header"]
            action_id = h["action_id"]
            goal_id = h.get("goal_id", goal_id)
            if h["agent_id"] != self.id:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "goal for agent %r reached member %r" % (h["agent_id"], self.id))
            action = self.actions.get(action_id)
            if action is None:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "member %s has no action %r (has: %s)"
                                % (self.id, action_id, ", ".join(sorted(self.actions))))

            def fb(progress, message, extra):
                if feedback_cb is not None:
                    params = {"progress": progress, "message": message}
                    params.update(extra)
                    feedback_cb(make_envelope(self.id, action_id, params, goal_id=goal_id))

            result = invoke(action, goal["params"], self.memory, logger=self.log.error, feedback_cb=fb,
                            cancel_event=cancel_event, caller=self._call, agent_id=self.id,
                            goal_id=goal_id, member=self)
            env = make_envelope(self.id, action_id, result, goal_id=goal_id, error_code=0, error_message="")
            encode(env)  # size/depth limits apply to results too
            return env
        except RatsError as e:
            return error_result(agent_id, action_id, e.code, e.message, goal_id, e.params)
        except Exception as e:  # never a dead member
            self.log.error("member %s: unexpected error:\n%s" % (self.id, traceback.format_exc()))
            return error_result(agent_id, action_id, ErrorCode.HARDWARE, "unexpected %s: %s" % (type(e).__name__, e), goal_id)
        finally:
            with self._active_lock:
                self._active -= 1
            self.last_activity = time.monotonic()

    def handle_cost(self, text):
        """Bid string (a goal envelope) → (error_code, error_message, cost). Read-only."""
        try:
            goal = parse_message(text)
            action_id = goal["header"]["action_id"]
            action = self.actions.get(action_id)
            if action is None:
                raise RatsError(ErrorCode.UNKNOWN_ACTION, "member %s has no action %r" % (self.id, action_id))
            return 0, "", estimate(action, goal["params"], self.memory)
        except RatsError as e:
            return int(e.code), e.message, 0.0
        except Exception as e:
            return int(ErrorCode.HARDWARE), "unexpected %s in cost: %s" % (type(e).__name__, e), 0.0

    def call_safe_state(self, why):
        try:
            self.log.info("member %s: safe state (%s)" % (self.id, why))
            self.safe_state()
        except Exception:
            self.log.error("member %s: safe_state() raised:\n%s" % (self.id, traceback.format_exc()))


class _StderrLog:
    def info(self, msg):
        print("[rats] " + msg, file=sys.stderr)

    warn = error = info
