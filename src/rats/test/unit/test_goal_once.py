"""At-most-once goals (issue 12 item 3): GoalThreads answers a re-sent goal id with the stored
result instead of running the action again. Fake actionlib handles, fake clock; no master."""
import json
import threading
import types

from rats.goal_threads import GoalThreads


class FakeHandle:
    def __init__(self, gid, text='{"header": {}, "params": {}}'):
        self._gid, self._text = gid, text
        self.accepted = False
        self.terminal = None       # ("succeeded" | "aborted" | "canceled", result json)
        self.done = threading.Event()

    def get_goal_id(self):
        return types.SimpleNamespace(id=self._gid)

    def get_goal(self):
        return types.SimpleNamespace(json=self._text)

    def set_accepted(self):
        self.accepted = True

    def _end(self, kind, msg):
        self.terminal = (kind, msg.json)
        self.done.set()

    def set_succeeded(self, msg):
        self._end("succeeded", msg)

    def set_aborted(self, msg, text=""):
        self._end("aborted", msg)

    def set_canceled(self, msg, text=""):
        self._end("canceled", msg)

    def publish_feedback(self, msg):
        pass


class Counter:
    """handle_goal: counts runs; optionally blocks until released; fails when told to."""

    def __init__(self, code=0, block=False):
        self.runs = 0
        self.code = code
        self.release = threading.Event()
        if not block:
            self.release.set()

    def __call__(self, text, feedback, cancel_event, goal_id):
        self.runs += 1
        self.release.wait(5.0)
        return {"header": {"protocol": 1, "agent_id": "alpha", "action_id": "count", "goal_id": goal_id,
                           "error_code": self.code, "error_message": "failing" if self.code else ""},
                "params": {"run": self.runs}}


def _threads(handler, **kw):
    now = [0.0]
    g = GoalThreads("alpha", handler, clock=lambda: now[0], **kw)
    return g, now


def test_resent_goal_id_gets_the_stored_result_and_does_not_run_again():
    c = Counter()
    g, _ = _threads(c)
    h1 = FakeHandle("g1")
    g.on_goal(h1)
    assert h1.done.wait(5.0)
    h2 = FakeHandle("g1")          # the client's re-send after a lost result
    g.on_goal(h2)
    assert h2.done.wait(5.0)
    assert c.runs == 1
    assert h2.accepted and h2.terminal == h1.terminal
    assert json.loads(h2.terminal[1])["params"] == {"run": 1}
    h3 = FakeHandle("g2")          # another id runs
    g.on_goal(h3)
    assert h3.done.wait(5.0) and c.runs == 2


def test_failed_goal_is_stored_with_its_code():
    c = Counter(code=5)
    g, _ = _threads(c)
    h1, h2 = FakeHandle("f"), FakeHandle("f")
    g.on_goal(h1)
    assert h1.done.wait(5.0)
    g.on_goal(h2)
    assert h2.done.wait(5.0)
    assert h1.terminal[0] == h2.terminal[0] == "aborted" and c.runs == 1
    assert g.finished("f")[0] == 5


def test_resend_while_running_waits_for_the_same_run():
    c = Counter(block=True)
    g, _ = _threads(c)
    h1, h2 = FakeHandle("r"), FakeHandle("r")
    g.on_goal(h1)
    g.on_goal(h2)
    assert not h2.done.wait(0.2)   # still running: no second run, no early answer
    c.release.set()
    assert h1.done.wait(5.0) and h2.done.wait(5.0)
    assert c.runs == 1 and h1.terminal == h2.terminal


def test_results_expire_by_age_and_by_count():
    c = Counter()
    g, now = _threads(c, keep_s=10.0, keep_max=3)
    for gid in ("a", "b", "c", "d"):
        h = FakeHandle(gid)
        g.on_goal(h)
        assert h.done.wait(5.0)
    assert g.finished("a") is None            # the oldest beyond keep_max
    assert g.finished("d") is not None
    now[0] = 11.0
    assert g.finished("d") is None            # older than keep_s
    h = FakeHandle("d")
    g.on_goal(h)
    assert h.done.wait(5.0) and c.runs == 5   # forgotten ids run again (bounded memory)
