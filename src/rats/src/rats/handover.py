"""The handover core task (SPEC §10) — a HOOK for the handover issue to fill.

``handover: {giver, receiver, variant}`` in a task file calls the function registered with
:func:`set_handover`, ``fn(ctx, giver, receiver, variant, timeout) -> dict``. ``ctx.call(agent,
action, params, timeout)`` reaches members; ``ctx.memory`` is the global memory.
``set_handover(fn, required_actions=(...))`` also names the actions both members must offer:
the core's task check (``rats check``, every run) refuses a handover whose giver or receiver lacks
one of them (:func:`required_actions`).

The default below is a plain sequence of member actions per variant (prepare, approach, close,
open, retreat) with a log in the result and in memory under ``handover/log/<n>``. It does no
handover-point negotiation; the handover issue replaces it (``rats.handover.set_handover(fn)``
from a module the core imports with ``~handover_module``).
"""
import time

_handler = None
_required = None

# what the default below calls on both members
DEFAULT_REQUIRED_ACTIONS = ("handover_prepare", "handover_approach", "handover_retreat", "gripper_open", "gripper_close")


def set_handover(fn, required_actions=None):
    """Register the handover step ``fn`` (None: back to the default) and the member actions it needs."""
    global _handler, _required
    _handler = fn
    _required = tuple(required_actions) if required_actions is not None else None


def get_handover():
    return _handler or default_handover


def required_actions():
    """The actions both handover members must offer (the registered step's, or the default's)."""
    if _handler is None:
        return DEFAULT_REQUIRED_ACTIONS
    return _required if _required is not None else ()


def default_handover(ctx, giver, receiver, variant, timeout=None):
    t0 = time.monotonic()
    params = {"giver": giver, "receiver": receiver, "variant": variant}
    if variant == "give":         # the giver brings the object to the receiver's handover pose
        seq = [(receiver, "handover_prepare"), (giver, "handover_approach")]
    elif variant == "take":       # the receiver fetches it from the giver
        seq = [(giver, "handover_prepare"), (receiver, "handover_approach")]
    else:                          # rendezvous: both move to the meeting point
        seq = [(giver, "handover_prepare"), (receiver, "handover_prepare"), (receiver, "handover_approach")]
    seq += [(receiver, "gripper_close"), (giver, "gripper_open"), (giver, "handover_retreat"),
            (receiver, "handover_retreat")]
    for i, (agent, action) in enumerate(seq):
        ctx.feedback(i / len(seq), "handover %s: %s/%s" % (variant, agent, action))
        ctx.call(agent, action, dict(params), timeout)
    log = {"variant": variant, "giver": giver, "receiver": receiver, "k": 1, "t": time.monotonic() - t0,
           "stamp": time.time()}
    n = len(ctx.memory.get("handover/log", {}) or {})
    ctx.memory.set("handover/log/%d" % n, log)
    ctx.local.setdefault("handovers", []).append(log)
    return log
