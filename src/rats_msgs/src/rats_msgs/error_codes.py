"""The RATS error codes (SPEC §10), defined once for every package.

Every failed result carries one of these in ``header.error_code``; 0 means success.
``doc/error_codes.md`` documents the same table (a unit test keeps the two in step).
"""
import enum


class ErrorCode(enum.IntEnum):
    OK = 0
    INVALID_JSON = 1        # the string is not JSON, too large (> 64 KiB) or nested too deep (> 32)
    SCHEMA = 2              # JSON, but not a valid envelope or not valid for the action's schema
    UNKNOWN_ACTION = 3      # no such action id (or member) here
    MISSING_PARAM = 4       # a required parameter or memory reference is missing
    PRECONDITION = 5        # the system state does not allow the action (nothing moved)
    UNREACHABLE = 6         # a pose or position cannot be reached
    TIMEOUT = 7             # the action or a member did not finish in time
    BUSY = 8                # the resource is taken by another goal
    MEMBER_LOST = 9         # a member stopped answering (heartbeat lost)
    ABORTED_BY_CORE = 10    # the core aborted the task
    HARDWARE = 11           # driver unreachable, motors off, command rejected
    PICKUP_FAILED = 21      # failure class 1 (thesis): pickup aborted
    NEGOTIATION_FAILED = 22 # failure class 2: handover-point negotiation exceeded
    HANDOVER_FAILED = 23    # failure class 3: wrong / failed handover


DESCRIPTIONS = {
    ErrorCode.OK: "success",
    ErrorCode.INVALID_JSON: "not valid JSON, larger than 64 KiB or nested deeper than 32 levels",
    ErrorCode.SCHEMA: "does not match the envelope or the action's input schema",
    ErrorCode.UNKNOWN_ACTION: "unknown action id or member",
    ErrorCode.MISSING_PARAM: "a required parameter or memory reference is missing",
    ErrorCode.PRECONDITION: "precondition not met; nothing moved",
    ErrorCode.UNREACHABLE: "target pose or position unreachable",
    ErrorCode.TIMEOUT: "timed out",
    ErrorCode.BUSY: "resource busy",
    ErrorCode.MEMBER_LOST: "a member stopped answering",
    ErrorCode.ABORTED_BY_CORE: "aborted by the core",
    ErrorCode.HARDWARE: "hardware or driver failure",
    ErrorCode.PICKUP_FAILED: "pickup failed (failure class 1)",
    ErrorCode.NEGOTIATION_FAILED: "handover negotiation exceeded its rounds (failure class 2)",
    ErrorCode.HANDOVER_FAILED: "handover failed (failure class 3)",
}


def describe(code):
    """Name and description of a code, e.g. ``'UNREACHABLE (6): target pose ...'``."""
    try:
        c = ErrorCode(int(code))
    except ValueError:
        return "UNKNOWN_CODE (%s)" % code
    return "%s (%d): %s" % (c.name, c.value, DESCRIPTIONS[c])
