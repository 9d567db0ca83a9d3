"""The JSON envelope of every RATS goal, feedback and result (SPEC §4, §10) and its limits."""
import json
import os

ENVELOPE_SCHEMA_FILE = os.path.join(os.path.dirname(os.path.abspath(__file__)), "envelope.schema.json")
MAX_MESSAGE_BYTES = 64 * 1024   # larger messages are refused (INVALID_JSON)
MAX_NESTING_DEPTH = 32          # deeper nesting is refused (INVALID_JSON)


def envelope_schema():
    """The JSON schema (a dict) every RATS goal, feedback and result must match."""
    with open(ENVELOPE_SCHEMA_FILE) as f:
        return json.load(f)
