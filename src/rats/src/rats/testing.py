"""Helpers to unit-test actions and members without a ROS master.

    from rats.testing import FakeContext
    ctx = FakeContext({"object": {"$ref": "objects/eraser"}},
                      memory={"objects/eraser/size": [0.06, 0.018, 0.012]})
    result = FindObj(member).execute(ctx)
    ctx.memory.get("objects/eraser/position"); ctx.feedback_log  # [(0.5, "halfway", {})]

``run_action(action, params, memory)`` runs the full pipeline instead (validation against the
schema, reference resolution, execute, write-back), like a member does for a goal.

``Heartbeats(core, members)`` beats for fake members as live member runtimes do. The helpers for
tests that start processes (``start_group``, ``stop_group``, ``free_port``, ``wait_until``) are
:mod:`ros_helpers.processes`.
"""
import threading

from rats_msgs.error_codes import ErrorCode

from rats.action import Context, invoke, resolve_refs
from rats.errors import RatsError
from rats.memory import DictMemory, MemoryStore


def make_memory(memory=None):
    """``None``/dict of {path: value}/MemoryStore → a memory object."""
    if isinstance(memory, MemoryStore) or (memory is not None and hasattr(memory, "get") and hasattr(memory, "list")
                                           and not isinstance(memory, dict)):
        return memory
    return DictMemory(memory or {})


class FakeContext(Context):
    """A Context for tests: params with ``{"$ref": path}`` resolved from ``memory``.

    ``memory``: {path: value} or a memory object; ``calls``: {(agent, action): fn(params) -> dict
    or dict} answering ``ctx.call``; ``feedback_log``: [(progress, message, extra)];
    ``ctx.cancel()`` makes ``cancel_requested()`` true.
    """

    def __init__(self, params=None, memory=None, calls=None, member=None, agent_id="test", action_id="test"):
        mem = make_memory(memory)
        resolved, self.refs = resolve_refs(params or {}, mem)
        self.feedback_log = []
        self.call_log = []
        self._answers = dict(calls or {})
        super().__init__(resolved, mem, feedback_cb=lambda p, m, e: self.feedback_log.append((p, m, e)),
                         cancel_event=threading.Event(), caller=self._fake_call, agent_id=agent_id,
                         action_id=action_id, member=member)

    def _fake_call(self, agent, action, params, timeout, ctx):
        self.call_log.append((agent, action, params))
        ans = self._answers.get((agent, action), self._answers.get(action))
        if ans is None:
            raise RatsError(ErrorCode.UNKNOWN_ACTION, "FakeContext: no answer for %s/%s" % (agent, action))
        return ans(params) if callable(ans) else dict(ans)


def run_action(action, params=None, memory=None, calls=None):
    """(result params, memory): the full goal pipeline of a member, without ROS."""
    mem = make_memory(memory)
    helper = FakeContext({}, mem, calls)
    result = invoke(action, params or {}, mem, caller=helper._fake_call, agent_id="test")
    return result, mem


class Heartbeats:
    """What each member runtime's heartbeat thread does, for a :class:`rats.core.Core` in a unit
    test: ``core.heartbeat(id)`` for every id in ``members`` each ``period`` s (wall), from a thread
    of its own. Without it fake members never beat, so a step that runs longer than the core's
    ``lost_after`` (5 s; a negotiation on a loaded machine) makes them MEMBER_LOST although they
    answer. ``stop()`` (or leaving the ``with`` block) ends the thread; ``stop(member)`` silences
    one member, as a killed one would be."""

    def __init__(self, core, members, period=0.5):
        self.core, self.period = core, float(period)
        self.members = set(members)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="fake-heartbeats", daemon=True)
        self._thread.start()

    def _run(self):
        while True:
            for m in sorted(self.members):
                self.core.heartbeat(m)
            if self._stop.wait(self.period):
                return

    def stop(self, member=None):
        if member is not None:
            self.members.discard(member)
            return
        self._stop.set()
        self._thread.join(5.0)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        return False
