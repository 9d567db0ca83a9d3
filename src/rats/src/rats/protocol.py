"""The RATS JSON envelope (SPEC §4, §10): pure parse/validate/build functions, no ROS.

    {"header": {"protocol": 1, "agent_id", "action_id", "goal_id", "error_code",
                "error_message"}, "params": {...}}

:func:`parse_message` is the single entry point for every incoming string (goal, feedback or
result): size limit (64 KiB), nesting limit (32), JSON, then the envelope schema. Anything wrong
raises :class:`RatsError` with INVALID_JSON or SCHEMA; it never raises anything else.
"""
import json

import jsonschema

from rats_msgs import MAX_MESSAGE_BYTES, MAX_NESTING_DEPTH, envelope_schema
from rats_msgs.envelope import make_envelope, nesting_depth_exceeds
from rats_msgs.error_codes import ErrorCode

from rats.errors import RatsError
from rats.names import ID_RE

_VALIDATOR = jsonschema.Draft202012Validator(envelope_schema())


def value_depth(value):
    """Nesting depth of a decoded JSON value (scalars 0, ``{}`` 1, ``{"a": []}`` 2)."""
    stack = [(value, 1)]
    best = 0
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict):
            best = max(best, d)
            stack.extend((x, d + 1) for x in v.values())
        elif isinstance(v, (list, tuple)):
            best = max(best, d)
            stack.extend((x, d + 1) for x in v)
    return best


def decode_json(text, what="message"):
    """JSON text → value, with the RATS limits. Raises RatsError(INVALID_JSON)."""
    if isinstance(text, bytes):
        try:
            text = text.decode("utf-8")
        except UnicodeDecodeError as e:
            raise RatsError(ErrorCode.INVALID_JSON, "%s is not UTF-8: %s" % (what, e))
    if not isinstance(text, str):
        raise RatsError(ErrorCode.INVALID_JSON, "%s is not a string" % what)
    size = len(text.encode("utf-8", "surrogatepass"))
    if size > MAX_MESSAGE_BYTES:
        raise RatsError(ErrorCode.INVALID_JSON, "%s is %d bytes, larger than the limit of %d"
                        % (what, size, MAX_MESSAGE_BYTES))
    if nesting_depth_exceeds(text):
        raise RatsError(ErrorCode.INVALID_JSON, "%s nests deeper than %d levels" % (what, MAX_NESTING_DEPTH))
    try:
        return json.loads(text)
    except (ValueError, RecursionError) as e:
        raise RatsError(ErrorCode.INVALID_JSON, "%s is not valid JSON: %s" % (what, e))


def validate_envelope(msg):
    """Raise RatsError(SCHEMA) naming the first problem if ``msg`` is not a valid envelope."""
    errors = sorted(_VALIDATOR.iter_errors(msg), key=lambda e: list(map(str, e.path)))
    if errors:
        e = errors[0]
        where = "/".join(map(str, e.path))
        raise RatsError(ErrorCode.SCHEMA, "envelope: %s at /%s" % (e.message, where))


def parse_message(text):
    """Goal/feedback/result string → envelope dict; RatsError(INVALID_JSON|SCHEMA) otherwise."""
    msg = decode_json(text)
    validate_envelope(msg)
    return msg


def encode(envelope):
    """Envelope dict → JSON string; RatsError(INVALID_JSON) if it breaks the limits."""
    try:
        text = json.dumps(envelope, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as e:
        raise RatsError(ErrorCode.INVALID_JSON, "not JSON-serialisable: %s" % e)
    if len(text.encode("utf-8", "surrogatepass")) > MAX_MESSAGE_BYTES:
        raise RatsError(ErrorCode.INVALID_JSON, "message is larger than %d bytes" % MAX_MESSAGE_BYTES)
    if nesting_depth_exceeds(text):
        raise RatsError(ErrorCode.INVALID_JSON, "message nests deeper than %d levels" % MAX_NESTING_DEPTH)
    return text


def _valid_id(value):
    return isinstance(value, str) and len(value) <= 64 and bool(ID_RE.match(value))


def error_result(agent_id, action_id, code, message, goal_id="", params=None):
    """A failed result envelope (dict). Ids that break the schema are replaced by 'unknown'."""
    agent_id = agent_id if _valid_id(agent_id) else "unknown"
    action_id = action_id if _valid_id(action_id) else "unknown"
    return make_envelope(agent_id, action_id, params or {}, goal_id=goal_id if isinstance(goal_id, str) else "",
                         error_code=int(code), error_message=message)
