"""Helpers to unit-test actions and members without a ROS master.

    from rats.testing import FakeContext
    ctx = FakeContext({"object": {"$ref": "objects/eraser"}},
                      memory={"objects/eraser/size": [0.06, 0.018, 0.012]})
    result = FindObj(member).execute(ctx)
    ctx.memory.get("objects/eraser/position"); ctx.feedback_log  # [(0.5, "halfway", {})]

``run_action(action, params, memory)`` runs the full pipeline instead (validation against the
schema, reference resolution, execute, write-back), like a member does for a goal.

For tests that start processes (rostests, tools/, tests/system/): ``start_group(args, log)`` runs
a command in its own process group with its output in ``log``; ``stop_group(proc)`` ends the
group, bounded (SIGINT, then SIGTERM, then SIGKILL). ``wait_until(pred, timeout)`` polls a
condition, bounded in wall time (and ends early once rospy, if imported, shuts down).
"""
import os
import signal
import socket
import subprocess
import sys
import threading
import time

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


# ---- processes a test starts -------------------------------------------------------------------
def wait_until(pred, timeout, period=0.01):
    """Poll pred() until true or ``timeout`` wall seconds passed (or rospy shut down); returns the
    last pred() value."""
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        rospy = sys.modules.get("rospy")
        if v or time.monotonic() > deadline or (rospy is not None and rospy.is_shutdown()):
            return v
        time.sleep(period)


def free_port():
    """A free TCP port on loopback (for a private ROS master)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


_ESCALATION = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)


def start_group(args, log, env=None, append=False):
    """``subprocess.Popen(args)`` in a new session (its own process group, so :func:`stop_group`
    reaches the nodes roslaunch or rosrun start), stdin closed, stdout and stderr into the file
    ``log`` (appended with ``append``)."""
    with open(log, "a" if append else "w") as f:
        return subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, env=env)


def stop_group(proc, timeout=15.0, first=signal.SIGINT):
    """End a process started in its own session and everything in its group: ``first`` (SIGINT:
    roslaunch and rospy shut down cleanly; SIGKILL: a crash), waiting up to ``timeout`` s, then
    the harder signals after it (SIGTERM, SIGKILL), up to 5 s each. Returns the exit code (None
    if even SIGKILL did not end it within its wait)."""
    wait = float(timeout)
    for sig in _ESCALATION[_ESCALATION.index(first):]:
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            wait = min(wait, 5.0)
    return proc.poll()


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
