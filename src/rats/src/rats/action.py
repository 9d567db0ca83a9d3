"""Action and Context (SPEC §4): the strategy an agent offers and the local context it runs in.

Pure Python, no ROS: :func:`invoke` is the whole life of one goal — resolve ``{"$ref": path}``
pointers from the global memory, validate the params against the action's schema, execute,
write changed referenced values back to the memory, return the result params — and the
member, the core and the unit tests all call it.
"""
import copy
import threading
import time
import traceback

import jsonschema

from rats_msgs.error_codes import ErrorCode

from rats.errors import RatsError
from rats.memory import check_path

REF_KEY = "$ref"


# ---- references into the global memory ---------------------------------------------------------
def is_ref(value):
    return isinstance(value, dict) and REF_KEY in value and set(value) <= {REF_KEY, "default"}


def find_refs(value, where=()):
    """[(location tuple, memory path)] of every ``{"$ref": path}`` inside ``value``."""
    out = []
    stack = [(value, tuple(where))]
    while stack:
        v, loc = stack.pop()
        if is_ref(v):
            out.append((loc, v[REF_KEY]))
        elif isinstance(v, dict):
            stack.extend((x, loc + (k,)) for k, x in v.items())
        elif isinstance(v, list):
            stack.extend((x, loc + (i,)) for i, x in enumerate(v))
    return sorted(out, key=lambda r: [str(x) for x in r[0]])


def check_refs(params):
    """RatsError(SCHEMA) if a reference's path is malformed."""
    for loc, path in find_refs(params):
        try:
            check_path(path)
        except RatsError as e:
            raise RatsError(ErrorCode.SCHEMA, "reference at /%s: %s" % ("/".join(map(str, loc)), e.message))


def _get_at(value, loc):
    for k in loc:
        value = value[k]
    return value


def _set_at(value, loc, new):
    if not loc:
        return new
    parent = _get_at(value, loc[:-1])
    parent[loc[-1]] = new
    return value


def resolve_refs(params, memory):
    """(resolved deep copy, [(location, path, resolved value)]).

    A missing path is RatsError(MISSING_PARAM) unless the reference has a ``"default"``.
    Resolved values are not searched for further references (no loops, no surprises).
    """
    resolved = copy.deepcopy(params)
    refs = []
    for loc, path in find_refs(params):
        ref = _get_at(params, loc)
        check_path(path)
        if "default" in ref:
            value = memory.get(path, copy.deepcopy(ref["default"]))
        else:
            try:
                value = memory.get(path)
            except RatsError as e:
                if e.code == ErrorCode.MISSING_PARAM:
                    raise RatsError(ErrorCode.MISSING_PARAM, "reference {\"$ref\": %r} at /%s: nothing in memory"
                                    % (path, "/".join(map(str, loc))))
                raise
        resolved = _set_at(resolved, loc, value)
        refs.append((loc, path, copy.deepcopy(value)))
    return resolved, refs


def write_back(params, refs, memory):
    """Write every referenced value the action changed in ``params`` back to its memory path."""
    written = []
    for loc, path, original in refs:
        try:
            current = _get_at(params, loc)
        except (KeyError, IndexError, TypeError):
            continue
        if current != original:
            memory.set(path, current)
            written.append(path)
    return written


# ---- Context -----------------------------------------------------------------------------------
class Context:
    """What an action sees while it runs.

    ``params``: the local context (dict), references already resolved; ``memory``: the global
    memory (``get/set/delete/list``); ``feedback(progress, message)``; ``cancel_requested()``;
    ``call(agent, action, params)``: run another member's action (RatsError on failure);
    ``local``: scratch dict that lives only while the action runs.
    """

    def __init__(self, params, memory, feedback_cb=None, cancel_event=None, caller=None,
                 agent_id="", action_id="", goal_id="", member=None, handover=None):
        self.params = params
        self.memory = memory
        self.agent_id = agent_id
        self.action_id = action_id
        self.goal_id = goal_id
        self.member = member
        self.local = {}
        self.started = time.monotonic()
        self._feedback_cb = feedback_cb
        self._cancel = cancel_event if cancel_event is not None else threading.Event()
        self._caller = caller
        self._handover = handover

    def feedback(self, progress, message="", **extra):
        """Report progress 0..1 (clamped) and a message; goes out as actionlib feedback."""
        try:
            p = float(progress)
        except (TypeError, ValueError):
            p = 0.0
        p = min(1.0, max(0.0, p))
        if self._feedback_cb:
            self._feedback_cb(p, str(message), extra)

    def cancel_requested(self):
        return self._cancel.is_set()

    def cancel(self):
        self._cancel.set()

    @property
    def cancel_event(self):
        return self._cancel

    def call(self, agent, action, params=None, timeout=None):
        """Run ``action`` on member ``agent`` ("any" = contract net where supported)."""
        if self._caller is None:
            raise RatsError(ErrorCode.UNKNOWN_ACTION, "this context cannot call other members")
        return self._caller(agent, action, params or {}, timeout, self)

    def handover(self, giver, receiver, variant, timeout=None):
        if self._handover is None:
            raise RatsError(ErrorCode.UNKNOWN_ACTION, "handover is a core task: run it through rats_core")
        return self._handover(self, giver, receiver, variant, timeout)

    def child(self, params=None, cancel_event=None, action_id=None):
        """A context for a sub-step: same memory, caller and feedback; its own params/cancel."""
        c = Context(self.params if params is None else params, self.memory, self._feedback_cb,
                    cancel_event or self._cancel, self._caller, self.agent_id,
                    action_id or self.action_id, self.goal_id, self.member, self._handover)
        c.local = self.local
        return c


# ---- Action ------------------------------------------------------------------------------------
def _schema_error(action_id, err):
    where = "/".join(map(str, err.path))
    if err.validator == "required":
        return RatsError(ErrorCode.MISSING_PARAM, "%s: %s%s" % (action_id, err.message, " at /" + where if where else ""))
    return RatsError(ErrorCode.SCHEMA, "%s: params%s: %s" % (action_id, "/" + where if where else "", err.message))


class Action:
    """One function an agent offers (strategy pattern; the member is the context).

    Subclasses set ``id``, ``description``, ``schema`` (JSON schema of ``params``) and
    implement ``execute(ctx) -> dict``; ``cost(ctx) -> float`` is a read-only estimate in
    seconds used for bidding (default 1.0). Raise :class:`RatsError` to fail with a code.
    """

    id = None
    description = ""
    schema = {"type": "object"}

    def __init__(self, member=None):
        self.member = member

    def cost(self, ctx):
        return 1.0

    def execute(self, ctx):
        raise RatsError(ErrorCode.UNKNOWN_ACTION, "%s: execute() not implemented" % self.id)

    # -- framework side --
    def validator(self):
        v = getattr(self, "_rats_validator", None)
        if v is None or getattr(self, "_rats_validator_schema", None) is not self.schema:
            cls = jsonschema.validators.validator_for(self.schema, default=jsonschema.Draft202012Validator)
            try:
                cls.check_schema(self.schema)
            except jsonschema.SchemaError as e:
                raise RatsError(ErrorCode.SCHEMA, "action %s has an invalid schema: %s" % (self.id, e.message))
            v = cls(self.schema)
            self._rats_validator = v
            self._rats_validator_schema = self.schema
        return v

    def validate(self, params):
        """RatsError(MISSING_PARAM or SCHEMA) naming the first problem; None if valid."""
        if not isinstance(params, dict):
            raise RatsError(ErrorCode.SCHEMA, "%s: params must be an object" % self.id)
        errors = sorted(self.validator().iter_errors(params), key=lambda e: (e.validator != "required", list(map(str, e.path))))
        if errors:
            raise _schema_error(self.id, errors[0])

    def describe(self):
        return {"id": self.id, "description": self.description, "schema": self.schema}


def _prepare(action, params, memory):
    """Check the references, resolve them from memory, validate: (resolved params, refs)."""
    if not isinstance(params, dict):
        raise RatsError(ErrorCode.SCHEMA, "%s: params must be an object" % action.id)
    check_refs(params)
    resolved, refs = resolve_refs(params, memory)
    action.validate(resolved)
    return resolved, refs


def invoke(action, params, memory, logger=None, **context_kw):
    """The life of one goal; returns the result params (dict) or raises RatsError.

    Any other exception from user code is logged with its traceback and becomes
    RatsError(HARDWARE, "unexpected ...") — the caller (a member) keeps running.
    """
    resolved, refs = _prepare(action, params, memory)
    ctx = Context(resolved, memory, action_id=action.id, **context_kw)
    try:
        result = action.execute(ctx)
    except RatsError:
        raise
    except Exception as e:  # error boundary: never a dead member
        if logger:
            logger("action %s raised:\n%s" % (action.id, traceback.format_exc()))
        raise RatsError(ErrorCode.HARDWARE, "unexpected %s in action %s: %s" % (type(e).__name__, action.id, e))
    if result is None:
        result = {}
    if not isinstance(result, dict):
        raise RatsError(ErrorCode.SCHEMA, "action %s returned %s, not a dict" % (action.id, type(result).__name__))
    write_back(ctx.params, refs, memory)
    return result


def estimate(action, params, memory):
    """Read-only bid: resolve references, validate, ``cost(ctx)`` (seconds, float ≥ 0)."""
    resolved, _ = _prepare(action, params, memory)
    ctx = Context(resolved, memory, action_id=action.id)
    try:
        c = float(action.cost(ctx))
    except RatsError:
        raise
    except Exception as e:
        raise RatsError(ErrorCode.HARDWARE, "unexpected %s in %s.cost: %s" % (type(e).__name__, action.id, e))
    if c != c or c < 0:
        raise RatsError(ErrorCode.PRECONDITION, "%s.cost returned %r" % (action.id, c))
    return c
