"""The echo server's answer (ROS-free): the protocol's smoke test.

:func:`answer` validates a goal string against the envelope schema and returns the result
envelope: the same header, the goal's ``params`` echoed, ``error_code`` 0 — or a non-zero code
(INVALID_JSON, SCHEMA). ``rats_msgs.ros_io`` serves it as an actionlib ``ActionServer`` at
``/<node>/rats`` (the ``echo_server`` node).
"""
import json

import jsonschema

from rats_msgs import MAX_MESSAGE_BYTES, MAX_NESTING_DEPTH, envelope_schema, nesting_depth_exceeds
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode

_VALIDATOR = jsonschema.Draft202012Validator(envelope_schema())


def answer(goal_json, agent_id="echo"):
    """Pure function: the result envelope (a dict) for a goal string."""
    if len(goal_json.encode("utf-8")) > MAX_MESSAGE_BYTES:
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.INVALID_JSON,
                             error_message="message larger than %d bytes" % MAX_MESSAGE_BYTES)
    if nesting_depth_exceeds(goal_json):
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.INVALID_JSON,
                             error_message="message nests deeper than %d levels" % MAX_NESTING_DEPTH)
    try:
        goal = json.loads(goal_json)
    except (ValueError, RecursionError) as e:
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.INVALID_JSON,
                             error_message="invalid JSON: %s" % e)
    errors = sorted(_VALIDATOR.iter_errors(goal), key=lambda e: list(e.path))
    if errors:
        return make_envelope(agent_id, "unknown", {}, error_code=ErrorCode.SCHEMA,
                             error_message="envelope: %s at /%s" % (errors[0].message,
                                                                    "/".join(map(str, errors[0].path))))
    h = goal["header"]
    return make_envelope(agent_id, h["action_id"], goal["params"], goal_id=h.get("goal_id", ""),
                         error_code=ErrorCode.OK, error_message="")
