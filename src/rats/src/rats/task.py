"""RATSTask (SPEC §4): actions made of actions, and task files (YAML), no ROS.

A task is a tree of nodes; every node runs against a :class:`rats.action.Context` whose
``call(agent, action, params, timeout)`` does the work (the core sends goals to members; a
member runs its own actions locally), so the semantics are unit-testable with a fake caller.

Node kinds (a task file uses the same shapes, see ``tasks/*.yaml``):

* ``Step(agent, action, params, timeout, store)`` — one action; ``agent: any`` = contract net;
  ``store: path`` writes the result params to the global memory.
* ``Serial([...])`` — in order; the first failure aborts the rest (a YAML list is serial).
* ``Parallel([...])`` — all at once (threads); fails with the first failure (in listed order)
  after every branch has ended; a failure asks the other branches to cancel.
* ``Fallback(body, alternative=None, on_failure=None)`` — ``try``/``else``: if ``body`` fails,
  ``else`` runs instead and decides the outcome; ``on_failure`` runs as cleanup (e.g. arm to
  candle) and the original error is still raised.
* ``Retry(body, times, delay)`` — up to ``times`` attempts (1..100).
* ``Handover(giver, receiver, variant)`` — the core's handover task (``ctx.handover``).

Task file::

    task: tidy_up                 # id
    description: find the eraser and pick it up
    steps:                        # serial
      - {name: find, agent: hawk, action: find_obj, params: {object: {$ref: objects/eraser}}}
      - parallel:
          - {agent: rose, action: candle}
          - {agent: dummy, action: candle}
      - try: {agent: rose, action: pickup, params: {object: {$ref: objects/eraser}}}
        on_failure: {agent: rose, action: candle}
      - retry: 3
        do: {agent: any, action: find_obj}
      - handover: {giver: rose, receiver: dummy, variant: give}
      # the variant may come from the memory when the step runs (a missing path -> the default):
      - handover: {giver: rose, receiver: dummy, variant: {$ref: scenario/variant, default: give}}
"""
import threading
import time

import yaml

from rats_msgs import MAX_MESSAGE_BYTES
from rats_msgs.error_codes import ErrorCode

from rats import names
from rats.action import Action, check_refs, is_ref
from rats.errors import RatsError
from rats.memory import check_path

MAX_RETRIES = 100
HANDOVER_VARIANTS = ("give", "take", "rendezvous")


def _fail_if_canceled(ctx, where):
    if ctx.cancel_requested():
        raise RatsError(ErrorCode.ABORTED_BY_CORE, "%s: task canceled" % where)


class Node:
    name = ""
    where = ""       # location in the task file, e.g. "steps[2].parallel[0]"

    def label(self):
        return self.where + (" (%s)" % self.name if self.name else "")

    def run(self, ctx):
        raise NotImplementedError

    def children(self):
        return []

    def walk(self):
        yield self
        for c in self.children():
            yield from c.walk()


class Step(Node):
    def __init__(self, action, agent=None, params=None, timeout=None, store=None, name=""):
        self.action = action
        self.agent = agent
        self.params = params or {}
        self.timeout = timeout
        self.store = store
        self.name = name

    def label(self):
        return "%s (%s%s/%s)" % (self.where or "step", (self.name + ": ") if self.name else "",
                                 self.agent or "self", self.action)

    def run(self, ctx):
        _fail_if_canceled(ctx, self.label())
        try:
            result = ctx.call(self.agent, self.action, self.params, self.timeout)
        except RatsError as e:
            raise RatsError(e.code, "%s: %s" % (self.label(), e.message), e.params)
        if self.store:
            ctx.memory.set(self.store, result)
        results = ctx.local.setdefault("results", {})
        if self.name:
            results[self.name] = result
        return result


class _Group(Node):
    """A node made of child nodes (Serial, Parallel)."""

    def __init__(self, nodes, name=""):
        self.nodes = list(nodes)
        self.name = name

    def children(self):
        return self.nodes


class Serial(_Group):
    def run(self, ctx):
        result = {}
        for n in self.nodes:
            _fail_if_canceled(ctx, n.label())
            result = n.run(ctx)
        return result


class Parallel(_Group):
    def run(self, ctx):
        branch_cancel = threading.Event()
        parent_cancel = ctx.cancel_event
        outcomes = [None] * len(self.nodes)

        def branch(i, node):
            sub = ctx.child(cancel_event=_AnyEvent(branch_cancel, parent_cancel))
            try:
                outcomes[i] = ("ok", node.run(sub))
            except RatsError as e:
                outcomes[i] = ("err", e)
                branch_cancel.set()
            except Exception as e:  # a bug in a caller must not hang the task
                outcomes[i] = ("err", RatsError(ErrorCode.HARDWARE, "%s: %s" % (node.label(), e)))
                branch_cancel.set()

        threads = [threading.Thread(target=branch, args=(i, n), daemon=True) for i, n in enumerate(self.nodes)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        errors = [o[1] for o in outcomes if o[0] == "err"]
        if errors:
            # prefer the root cause over the branches that were canceled because of it
            real = [e for e in errors if e.code != ErrorCode.ABORTED_BY_CORE] or errors
            raise real[0]
        return {"branches": [o[1] for o in outcomes]}


class _AnyEvent:
    """is_set() if any of the events is set; set() sets the first."""

    def __init__(self, *events):
        self.events = events

    def is_set(self):
        return any(e.is_set() for e in self.events)

    def set(self):
        self.events[0].set()

    def wait(self, timeout=None):
        deadline = None if timeout is None else time.monotonic() + timeout
        while not self.is_set():
            if deadline is not None and time.monotonic() >= deadline:
                return False
            time.sleep(0.01)
        return True


class Fallback(Node):
    def __init__(self, body, alternative=None, on_failure=None, name=""):
        if alternative is None and on_failure is None:
            raise ValueError("a fallback needs 'else' or 'on_failure'")
        self.body = body
        self.alternative = alternative
        self.on_failure = on_failure
        self.name = name

    def children(self):
        return [n for n in (self.body, self.alternative, self.on_failure) if n is not None]

    def run(self, ctx):
        try:
            return self.body.run(ctx)
        except RatsError as e:
            failures = ctx.local.setdefault("recovered", [])
            failures.append({"where": self.body.label(), "error_code": int(e.code), "error_message": e.message})
            if self.on_failure is not None:
                try:
                    self.on_failure.run(ctx.child(cancel_event=threading.Event()))  # cleanup runs even if canceled
                except RatsError as e2:
                    raise RatsError(e.code, "%s; and the on_failure recovery failed too: %s" % (e.message, e2.message))
                if self.alternative is None:
                    raise
            if ctx.cancel_requested():
                raise
            return self.alternative.run(ctx)


def check_retry_count(times):
    """ValueError unless ``times`` is an integer 1..MAX_RETRIES (bools are not counts)."""
    if not isinstance(times, int) or isinstance(times, bool) or not 1 <= times <= MAX_RETRIES:
        raise ValueError("retry count must be an integer 1..%d, not %r" % (MAX_RETRIES, times))


class Retry(Node):
    def __init__(self, body, times, delay=0.0, name=""):
        check_retry_count(times)
        self.body = body
        self.times = times
        self.delay = float(delay)
        self.name = name

    def children(self):
        return [self.body]

    def run(self, ctx):
        last = None
        for attempt in range(1, self.times + 1):
            _fail_if_canceled(ctx, self.label())
            try:
                result = self.body.run(ctx)
                ctx.local.setdefault("attempts", {})[self.label()] = attempt
                return result
            except RatsError as e:
                last = e
                if e.code == ErrorCode.ABORTED_BY_CORE or ctx.cancel_requested():
                    raise
                if attempt < self.times:
                    ctx.feedback(0.0, "%s: attempt %d/%d failed (%s), retrying" % (self.label(), attempt, self.times, e.message))
                    if self.delay > 0 and ctx.cancel_event.wait(self.delay):
                        raise RatsError(ErrorCode.ABORTED_BY_CORE, "%s: task canceled" % self.label())
        raise RatsError(last.code, "%s: failed %d times; last: %s" % (self.label(), self.times, last.message), last.params)


class Handover(Node):
    def __init__(self, giver, receiver, variant="give", timeout=None, name=""):
        self.giver = giver
        self.receiver = receiver
        self.variant = variant
        self.timeout = timeout
        self.name = name

    def resolved_variant(self, ctx):
        """The variant: the literal, or a ``{$ref: path, default: v}`` read from the memory now."""
        v = self.variant
        if is_ref(v):
            try:
                v = ctx.memory.get(v["$ref"], v["default"]) if "default" in v else ctx.memory.get(v["$ref"])
            except RatsError as e:
                raise RatsError(e.code, "%s: variant: %s" % (self.label(), e.message))
        if v not in HANDOVER_VARIANTS:
            raise RatsError(ErrorCode.SCHEMA, "%s: handover variant must be one of %s, not %r"
                            % (self.label(), ", ".join(HANDOVER_VARIANTS), v))
        return v

    def run(self, ctx):
        _fail_if_canceled(ctx, self.label())
        return ctx.handover(self.giver, self.receiver, self.resolved_variant(ctx), self.timeout)


class Task(Action):
    """A task is an action: ``Task("pickup", Serial([...]))`` joins a member's action list,
    or the core runs one from a task file. ``execute`` runs the tree and returns
    ``{"result": last step's result, "results": {step name: result}, "recovered": [...]}``."""

    def __init__(self, task_id, root, description="", schema=None, member=None):
        super().__init__(member)
        if not names.ID_RE.match(task_id or ""):
            raise ValueError("task id %r must match [a-z][a-z0-9_]*" % (task_id,))
        self.id = task_id
        self.root = root
        self.description = description or "task %s" % task_id
        self.schema = schema or {"type": "object"}

    def steps(self):
        return [n for n in self.root.walk() if isinstance(n, (Step, Handover))]

    def cost(self, ctx):
        return float(len(self.steps()))

    def execute(self, ctx):
        last = self.root.run(ctx)
        out = {"result": last}
        for key in ("results", "recovered", "attempts", "handovers", "awards", "steps_done"):
            if key in ctx.local:
                out[key] = ctx.local[key]
        return out


# ---- task files -------------------------------------------------------------------------------
class TaskFileError(RatsError):
    def __init__(self, where, message):
        super().__init__(ErrorCode.SCHEMA, "task file: %s: %s" % (where, message))
        self.where = where


_STEP_KEYS = {"name", "agent", "action", "params", "timeout", "store"}
_COMMON = {"name"}


def _number(value, where, key, minimum=0.0):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value < minimum:
        raise TaskFileError(where, "%s must be a number >= %g, not %r" % (key, minimum, value))
    return float(value)


def _timeout(data, where):
    """The step's optional ``timeout`` (s, > 0) or None."""
    timeout = data.get("timeout")
    return None if timeout is None else _number(timeout, where, "timeout", 0.001)


def _ident(value, where, key, allow_any=False):
    if allow_any and value == "any":
        return value
    if not isinstance(value, str) or not names.ID_RE.match(value) or len(value) > 64:
        raise TaskFileError(where, "%s must be an id matching [a-z][a-z0-9_]*, not %r" % (key, value))
    return value


def _parse_node(data, where, default_agent):
    """One step of a task file (a mapping of one kind, or a list = serial) → its Node, tagged with
    ``where``; TaskFileError naming the step."""
    if isinstance(data, list):
        if not data:
            raise TaskFileError(where, "an empty list of steps")
        return _tag(Serial([_parse_node(d, "%s[%d]" % (where, i), default_agent) for i, d in enumerate(data)]), where)
    if not isinstance(data, dict):
        raise TaskFileError(where, "a step must be a mapping or a list, not %s" % type(data).__name__)
    name = data.get("name", "")
    if not isinstance(name, str):
        raise TaskFileError(where, "name must be a string")
    kinds = [k for k in _KINDS if k in data]
    if len(kinds) != 1:
        raise TaskFileError(where, "a step needs exactly one of action, serial/steps, parallel, try, retry, handover"
                            " (found %s)" % (", ".join(kinds) or "none"))
    kind = kinds[0]
    allowed, parse = _KINDS[kind]
    bad = sorted(set(data) - (allowed or {kind}) - _COMMON)
    if bad:
        raise TaskFileError(where, "unknown key%s %s" % ("s" if len(bad) > 1 else "", ", ".join(map(repr, bad))))
    return _tag(parse(data, kind, where, default_agent, name), where)


def _checked_refs(params, where, prefix=""):
    """``params`` after check_refs; its error as a TaskFileError of the step."""
    try:
        check_refs(params)
    except RatsError as e:
        raise TaskFileError(where, prefix + e.message)
    return params


def _parse_step(data, kind, where, default_agent, name):
    action = _ident(data["action"], where, "action")
    agent = data.get("agent", default_agent)
    if agent is None:
        raise TaskFileError(where, "step %r needs an agent (a member id or 'any')" % action)
    agent = _ident(agent, where, "agent", allow_any=True)
    params = data.get("params", {})
    if params is None:
        params = {}
    if not isinstance(params, dict):
        raise TaskFileError(where, "params must be a mapping")
    _checked_refs(params, where)
    timeout = _timeout(data, where)
    store = data.get("store")
    if store is not None:
        try:
            check_path(store)
        except RatsError as e:
            raise TaskFileError(where, "store: " + e.message)
    return Step(action, agent, params, timeout, store, name)


def _parse_group(data, kind, where, default_agent, name):
    """serial / steps / parallel: a non-empty list of steps."""
    items = data[kind]
    if not isinstance(items, list) or not items:
        raise TaskFileError(where, "%s must be a non-empty list" % kind)
    subs = [_parse_node(d, "%s.%s[%d]" % (where, kind, i), default_agent) for i, d in enumerate(items)]
    return Parallel(subs, name) if kind == "parallel" else Serial(subs, name)


def _parse_try(data, kind, where, default_agent, name):
    if "else" not in data and "on_failure" not in data:
        raise TaskFileError(where, "try needs 'else' or 'on_failure'")
    body = _parse_node(data["try"], where + ".try", default_agent)
    alt = _parse_node(data["else"], where + ".else", default_agent) if "else" in data else None
    onf = _parse_node(data["on_failure"], where + ".on_failure", default_agent) if "on_failure" in data else None
    return Fallback(body, alt, onf, name)


def _parse_retry(data, kind, where, default_agent, name):
    times = data["retry"]
    try:
        check_retry_count(times)
    except ValueError as e:
        raise TaskFileError(where, str(e))
    if "do" not in data:
        raise TaskFileError(where, "retry needs 'do' (the steps to repeat)")
    delay = _number(data.get("delay", 0.0), where, "delay")
    return Retry(_parse_node(data["do"], where + ".do", default_agent), times, delay, name)


def _parse_handover(data, kind, where, default_agent, name):
    h = data["handover"]
    if not isinstance(h, dict):
        raise TaskFileError(where, "handover must be a mapping {giver, receiver, variant}")
    bad = sorted(set(h) - {"giver", "receiver", "variant"})
    if bad:
        raise TaskFileError(where, "handover: unknown key %s" % ", ".join(map(repr, bad)))
    for k in ("giver", "receiver"):
        if k not in h:
            raise TaskFileError(where, "handover needs %r" % k)
    giver = _ident(h["giver"], where, "handover.giver")
    receiver = _ident(h["receiver"], where, "handover.receiver")
    if giver == receiver:
        raise TaskFileError(where, "handover giver and receiver are both %r" % giver)
    return Handover(giver, receiver, _handover_variant(h.get("variant", "give"), where), _timeout(data, where), name)


def _handover_variant(variant, where):
    """A handover's variant: one of HANDOVER_VARIANTS, or a memory reference read when the step
    runs ({$ref: scenario/variant, default: give}) whose default is one of them."""
    if is_ref(variant):
        _checked_refs({"variant": variant}, where)
        if "default" in variant and variant["default"] not in HANDOVER_VARIANTS:
            raise TaskFileError(where, "handover variant default must be one of %s, not %r"
                                % (", ".join(HANDOVER_VARIANTS), variant["default"]))
    elif variant not in HANDOVER_VARIANTS:
        raise TaskFileError(where, "handover variant must be one of %s, not %r" % (", ".join(HANDOVER_VARIANTS), variant))
    return variant


# a step's kind -> (the keys it may have besides name, None = just the kind; its parser)
_KINDS = {"action": (_STEP_KEYS, _parse_step), "serial": (None, _parse_group), "steps": (None, _parse_group),
          "parallel": (None, _parse_group), "try": ({"try", "else", "on_failure"}, _parse_try),
          "retry": ({"retry", "do", "delay"}, _parse_retry), "handover": ({"handover", "timeout"}, _parse_handover)}


def _tag(node, where):
    node.where = where
    return node


def parse_task(data, default_id="task", default_agent=None):
    """A decoded task file (dict or list) → :class:`Task`; TaskFileError (SCHEMA) naming the step."""
    if isinstance(data, list):
        data = {"steps": data}
    if not isinstance(data, dict):
        raise TaskFileError("top level", "a task file is a mapping with 'steps' (or a list of steps)")
    bad = sorted(set(data) - {"task", "description", "steps", "params"})
    if bad:
        raise TaskFileError("top level", "unknown key %s (allowed: task, description, steps)" % ", ".join(map(repr, bad)))
    if "steps" not in data:
        raise TaskFileError("top level", "no 'steps'")
    task_id = data.get("task", default_id)
    if not isinstance(task_id, str) or not names.ID_RE.match(task_id):
        raise TaskFileError("task", "the task id must match [a-z][a-z0-9_]*, not %r" % (task_id,))
    desc = data.get("description", "")
    if not isinstance(desc, str):
        raise TaskFileError("description", "must be a string")
    steps = data["steps"]
    if not isinstance(steps, list):
        steps = [steps]
    root = _parse_node(steps, "steps", default_agent)
    return Task(task_id, root, desc)


def load_task_text(text, default_id="task", default_agent=None):
    """Task file content (YAML, read with yaml.safe_load) → Task. RatsError on any problem."""
    if not isinstance(text, str):
        raise RatsError(ErrorCode.SCHEMA, "task file content must be a string")
    if len(text.encode("utf-8", "surrogatepass")) > MAX_MESSAGE_BYTES:
        raise RatsError(ErrorCode.INVALID_JSON, "task file larger than %d bytes" % MAX_MESSAGE_BYTES)
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = " at line %d, column %d" % (mark.line + 1, mark.column + 1) if mark else ""
        raise RatsError(ErrorCode.SCHEMA, "task file is not valid YAML%s: %s" % (where, getattr(e, "problem", e)))
    except RecursionError:
        raise RatsError(ErrorCode.INVALID_JSON, "task file nested too deeply")
    return parse_task(data, default_id, default_agent)
