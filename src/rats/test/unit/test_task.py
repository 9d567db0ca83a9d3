"""Task semantics (serial abort, parallel, fallback, retry, nesting) and task-file validation."""
import threading
import time

import pytest

from rats import RatsError
from rats.action import Context
from rats.memory import DictMemory
from rats.task import (Fallback, Parallel, Retry, Serial, Step, Task, TaskFileError, load_task_text,
                       parse_task)
from rats_msgs.error_codes import ErrorCode


class Recorder:
    """A fake caller: records calls; `fail` maps (agent, action) → code or a list of codes per attempt."""

    def __init__(self, fail=None, delay=0.0):
        self.calls = []
        self.fail = dict(fail or {})
        self.delay = delay
        self.lock = threading.Lock()
        self.active = 0
        self.max_active = 0

    def __call__(self, agent, action, params, timeout, ctx):
        with self.lock:
            self.calls.append((agent, action))
            self.active += 1
            self.max_active = max(self.max_active, self.active)
        try:
            if self.delay:
                time.sleep(self.delay)
            f = self.fail.get((agent, action))
            if isinstance(f, list):
                f = f.pop(0) if f else None
            if f:
                raise RatsError(f, "%s/%s failed" % (agent, action))
            return {"done": "%s/%s" % (agent, action), "params": params}
        finally:
            with self.lock:
                self.active -= 1


def run(task, caller, memory=None):
    ctx = Context({}, memory or DictMemory(), caller=caller)
    return task.execute(ctx)


def s(agent, action, **kw):
    return Step(action, agent, **kw)


def test_serial_aborts_on_first_failure():
    rec = Recorder(fail={("b", "two"): ErrorCode.UNREACHABLE})
    t = Task("t", Serial([s("a", "one"), s("b", "two"), s("c", "three")]))
    with pytest.raises(RatsError) as e:
        run(t, rec)
    assert e.value.code == ErrorCode.UNREACHABLE
    assert rec.calls == [("a", "one"), ("b", "two")]


def test_parallel_runs_at_once_and_reports_failure_after_all_end():
    rec = Recorder(delay=0.5)
    t = Task("t", Parallel([s("a", "x"), s("b", "y"), s("c", "z")]))
    t0 = time.monotonic()
    out = run(t, rec)
    assert time.monotonic() - t0 < 1.25      # one after the other would take 1.5 s
    assert rec.max_active == 3
    assert len(out["result"]["branches"]) == 3
    rec = Recorder(fail={("b", "y"): ErrorCode.HARDWARE})
    with pytest.raises(RatsError) as e:
        run(Task("t", Parallel([s("a", "x"), s("b", "y")])), rec)
    assert e.value.code == ErrorCode.HARDWARE
    assert set(rec.calls) == {("a", "x"), ("b", "y")}


def test_fallback_else_recovers_and_on_failure_cleans_up_but_fails():
    rec = Recorder(fail={("rose", "pickup"): ErrorCode.PICKUP_FAILED})
    t = Task("t", Fallback(s("rose", "pickup"), alternative=s("dummy", "pickup")))
    out = run(t, rec)
    assert out["result"]["done"] == "dummy/pickup"
    assert out["recovered"][0]["error_code"] == ErrorCode.PICKUP_FAILED
    rec = Recorder(fail={("rose", "pickup"): ErrorCode.PICKUP_FAILED})
    t = Task("t", Serial([Fallback(s("rose", "pickup"), on_failure=s("rose", "candle")), s("rose", "place")]))
    with pytest.raises(RatsError) as e:
        run(t, rec)
    assert e.value.code == ErrorCode.PICKUP_FAILED
    assert rec.calls == [("rose", "pickup"), ("rose", "candle")]   # candle ran, place did not


def test_bounded_retry():
    rec = Recorder(fail={("eye", "find"): [ErrorCode.UNREACHABLE, ErrorCode.UNREACHABLE]})
    out = run(Task("t", Retry(s("eye", "find"), 3)), rec)
    assert rec.calls.count(("eye", "find")) == 3
    assert list(out["attempts"].values()) == [3]
    rec = Recorder(fail={("eye", "find"): [ErrorCode.UNREACHABLE] * 10})
    with pytest.raises(RatsError) as e:
        run(Task("t", Retry(s("eye", "find"), 4)), rec)
    assert rec.calls.count(("eye", "find")) == 4
    assert "4 times" in e.value.message
    with pytest.raises(ValueError):
        Retry(s("a", "b"), 0)


def test_nesting_and_tasks_are_actions():
    rec = Recorder(fail={("a", "bad"): ErrorCode.PRECONDITION})
    inner = Serial([Fallback(s("a", "bad"), alternative=Parallel([s("b", "p"), s("c", "q")])), s("d", "last")])
    t = Task("outer", Retry(inner, 2))
    out = run(t, rec)
    assert out["result"]["done"] == "d/last"
    assert rec.calls[0] == ("a", "bad") and rec.calls[-1] == ("d", "last")
    assert t.describe()["id"] == "outer"


def test_step_store_and_named_results():
    mem = DictMemory()
    out = run(Task("t", Serial([s("hawk", "find", name="find", store="objects/eraser/last")])), Recorder(), mem)
    assert mem.get("objects/eraser/last")["done"] == "hawk/find"
    assert out["results"]["find"]["done"] == "hawk/find"


def test_cancel_stops_a_serial_task():
    rec = Recorder()
    ev = threading.Event()
    ev.set()
    ctx = Context({}, DictMemory(), caller=rec, cancel_event=ev)
    with pytest.raises(RatsError) as e:
        Task("t", Serial([s("a", "x")])).execute(ctx)
    assert e.value.code == ErrorCode.ABORTED_BY_CORE
    assert rec.calls == []


TASK_FILE = """
task: tidy_up
description: find, pick, hand over
steps:
  - {name: find, agent: hawk, action: find_obj, params: {object: {$ref: objects/eraser}}}
  - parallel:
      - {agent: rose, action: candle}
      - {agent: dummy, action: candle}
  - try: {agent: rose, action: pickup, timeout: 60}
    on_failure: {agent: rose, action: candle}
  - retry: 3
    delay: 0.1
    do:
      - {agent: any, action: find_obj}
  - handover: {giver: rose, receiver: dummy, variant: give}
"""


def test_task_file_parses_into_the_tree():
    t = load_task_text(TASK_FILE)
    assert t.id == "tidy_up"
    steps = t.steps()
    assert [getattr(n, "action", "handover") for n in steps] == [
        "find_obj", "candle", "candle", "pickup", "candle", "find_obj", "handover"]
    assert steps[0].params == {"object": {"$ref": "objects/eraser"}}
    assert steps[5].agent == "any"
    assert steps[3].timeout == 60.0


@pytest.mark.parametrize("text,where", [
    ("steps:\n  - {agent: hawk, action: find_obj}\n  - {agent: rose, actoin: pickup}\n", "steps[1]"),
    ("steps:\n  - parallel:\n      - {agent: rose, action: candle}\n      - {agent: Dummy, action: candle}\n",
     "steps[0].parallel[1]"),
    ("steps:\n  - retry: 0\n    do: {agent: a, action: b}\n", "steps[0]"),
    ("steps:\n  - retry: 2\n", "steps[0]"),
    ("steps:\n  - try: {agent: a, action: b}\n", "steps[0]"),
    ("steps:\n  - {agent: a, action: b, params: {x: {$ref: Bad/Path}}}\n", "steps[0]"),
    ("steps:\n  - {action: b}\n", "steps[0]"),
    ("steps:\n  - handover: {giver: rose, receiver: rose}\n", "steps[0]"),
    ("steps:\n  - handover: {giver: rose, receiver: dummy, variant: throw}\n", "steps[0]"),
    ("steps:\n  - {agent: a, action: b, timeout: -1}\n", "steps[0]"),
    ("stepz: []\n", "top level"),
])
def test_task_file_errors_name_the_step(text, where):
    with pytest.raises(RatsError) as e:
        load_task_text(text)
    assert e.value.code == ErrorCode.SCHEMA
    assert where in e.value.message, e.value.message


def test_task_file_is_safe_yaml():
    with pytest.raises(RatsError) as e:
        load_task_text("steps: !!python/object/apply:os.system ['true']\n")
    assert e.value.code == ErrorCode.SCHEMA
    with pytest.raises(RatsError) as e:
        load_task_text("steps: [\n")
    assert "line" in e.value.message


def test_list_top_level_and_default_agent():
    t = parse_task([{"action": "open"}, {"action": "close"}], default_id="grip", default_agent="rose")
    assert [n.agent for n in t.steps()] == ["rose", "rose"]
    with pytest.raises(TaskFileError):
        parse_task([{"action": "open"}])


def test_member_task_runs_its_own_actions_locally():
    from rats.member import Member
    from rats.protocol import encode
    from rats_msgs.envelope import make_envelope
    from rats.task import Task as T
    from rats.toy import Add, Fail, Echo

    class Rose(Member):
        def __init__(self):
            self.safe = 0
            task = T("pick", parse_task([{"action": "add", "params": {"a": 1, "b": 2}},
                                         {"try": {"action": "fail"}, "on_failure": {"action": "safe"}}],
                                        default_agent="rose").root, "a member-local task")
            super().__init__("rose", actions=[Add(self), Fail(self), Echo(self)], tasks=[task])
            self.cost_scale = 1.0

        def safe_state(self):
            self.safe += 1

    rose = Rose()
    assert [t["id"] for t in rose.describe()["tasks"]] == ["pick"]
    res = rose.handle_goal(encode(make_envelope("rose", "pick", {})))
    assert res["header"]["error_code"] == ErrorCode.PRECONDITION      # fail → on_failure ran, error kept
    assert rose.safe == 1
    assert "steps[1].try" in res["header"]["error_message"]


def test_handover_variant_from_memory_with_default():
    from rats.memory import DictMemory
    t = load_task_text("steps:\n  - handover: {giver: rose, receiver: dummy,"
                       " variant: {$ref: scenario/variant, default: give}}\n")
    node = t.steps()[0]
    seen = []

    class Ctx:
        memory = DictMemory()

        def cancel_requested(self):
            return False

        def handover(self, giver, receiver, variant, timeout):
            seen.append(variant)
            return {}

    ctx = Ctx()
    node.run(ctx)
    ctx.memory.set("scenario/variant", "rendezvous")
    node.run(ctx)
    ctx.memory.set("scenario/variant", "throw")
    with pytest.raises(RatsError) as e:
        node.run(ctx)
    assert e.value.code == ErrorCode.SCHEMA and "throw" in e.value.message
    assert seen == ["give", "rendezvous"]
    with pytest.raises(RatsError) as e:      # no default and nothing in memory
        load_task_text("steps:\n  - handover: {giver: rose, receiver: dummy, variant: {$ref: scenario/v}}\n"
                       ).steps()[0].run(Ctx())
    assert e.value.code == ErrorCode.MISSING_PARAM and "steps[0]" in e.value.message


@pytest.mark.parametrize("variant", ["{$ref: Bad/Path}", "{$ref: scenario/variant, default: throw}"])
def test_handover_variant_reference_errors_name_the_step(variant):
    with pytest.raises(RatsError) as e:
        load_task_text("steps:\n  - handover: {giver: rose, receiver: dummy, variant: %s}\n" % variant)
    assert e.value.code == ErrorCode.SCHEMA and "steps[0]" in e.value.message
