"""The JSON envelope of every RATS goal, feedback and result (SPEC §4, §10) and its limits."""
import json
import os

ENVELOPE_SCHEMA_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "envelope.schema.json")
MAX_MESSAGE_BYTES = 64 * 1024   # larger messages are refused (INVALID_JSON)
MAX_NESTING_DEPTH = 32          # deeper nesting is refused (INVALID_JSON)
PROTOCOL = 1                    # header.protocol


def make_envelope(agent_id, action_id, params=None, goal_id="", error_code=None, error_message=None):
    """Build an envelope dict. Results pass ``error_code`` (0 = OK)."""
    header = {"protocol": PROTOCOL, "agent_id": agent_id, "action_id": action_id}
    if goal_id:
        header["goal_id"] = str(goal_id)[:256]
    if error_code is not None:
        header["error_code"] = int(error_code)
        header["error_message"] = "" if error_message is None else str(error_message)
    return {"header": header, "params": {} if params is None else params}


def envelope_schema():
    """The JSON schema (a dict) every RATS goal, feedback and result must match."""
    with open(ENVELOPE_SCHEMA_FILE) as f:
        return json.load(f)


def nesting_depth_exceeds(text, limit=MAX_NESTING_DEPTH):
    """True if the JSON text nests arrays/objects deeper than ``limit`` (scan, no parse).

    Brackets inside strings are skipped, so it is exact for valid JSON and safe for any text.
    """
    depth = 0
    in_string = False
    escape = False
    for ch in text:
        if in_string:
            if escape:
                escape = False
            elif ch == "\\":
                escape = True
            elif ch == '"':
                in_string = False
        elif ch == '"':
            in_string = True
        elif ch in "[{":
            depth += 1
            if depth > limit:
                return True
        elif ch in "]}":
            depth -= 1
    return False
