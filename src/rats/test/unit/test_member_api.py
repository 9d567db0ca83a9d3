"""The API other packages build on: Action, Member, RatsError, FakeContext (no master)."""
import json

import pytest

from rats import Action, Member, RatsError
from rats.protocol import encode
from rats.testing import FakeContext, run_action
from rats.toy import ToyMember
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode


class FindObj(Action):
    id = "find_obj"
    description = "find an object"
    schema = {"type": "object", "required": ["object"],
              "properties": {"object": {"type": "object", "required": ["size"]}, "name": {"type": "string"}}}

    def cost(self, ctx):
        return 2.5

    def execute(self, ctx):
        ctx.feedback(0.5, "halfway")
        size = ctx.params["object"]["size"]
        ctx.memory.set("objects/%s/position" % ctx.params.get("name", "eraser"),
                       {"frame": "map", "xyz": [1.0, 2.0, size[2] / 2], "yaw": 0.0, "stamp": 0.0, "source": "hawk"})
        return {"found": True}


class Hawk(Member):
    def __init__(self):
        self.safe = 0
        super().__init__("hawk", actions=[FindObj(self)])

    def safe_state(self):
        self.safe += 1


def goal(agent, action, params, goal_id="g1"):
    return encode(make_envelope(agent, action, params, goal_id=goal_id))


def test_fake_context_resolves_refs_and_records_feedback():
    ctx = FakeContext({"object": {"$ref": "objects/eraser"}}, memory={"objects/eraser/size": [0.06, 0.018, 0.012]})
    assert ctx.params["object"] == {"size": [0.06, 0.018, 0.012]}
    assert FindObj(None).execute(ctx) == {"found": True}
    assert ctx.memory.get("objects/eraser/position")["xyz"][2] == pytest.approx(0.006)
    assert ctx.feedback_log == [(0.5, "halfway", {})]
    assert not ctx.cancel_requested()
    ctx.cancel()
    assert ctx.cancel_requested()


def test_member_handles_goal_and_writes_memory():
    hawk = Hawk()
    from rats.memory import DictMemory
    hawk.memory = DictMemory({"objects/eraser/size": [0.06, 0.018, 0.012]})
    fb = []
    res = hawk.handle_goal(goal("hawk", "find_obj", {"object": {"$ref": "objects/eraser"}}), fb.append)
    assert res["header"]["error_code"] == 0, res
    assert res["header"]["goal_id"] == "g1"
    assert res["params"] == {"found": True}
    assert fb and fb[0]["params"]["progress"] == 0.5
    assert hawk.memory.get("objects/eraser/position/source") == "hawk"


def test_member_without_core_memory_fails_clearly():
    hawk = Hawk()  # no runtime: memory is unavailable
    res = hawk.handle_goal(goal("hawk", "find_obj", {"object": {"size": [1, 1, 1]}}))
    assert res["header"]["error_code"] == ErrorCode.MEMBER_LOST
    assert "core" in res["header"]["error_message"]
    # an action that needs no memory still works
    toy = ToyMember("alpha")
    res = toy.handle_goal(goal("alpha", "add", {"a": 1, "b": 2}))
    assert res["header"]["error_code"] == 0 and res["params"] == {"sum": 3}


@pytest.mark.parametrize("text,code", [
    ('{"header": ', ErrorCode.INVALID_JSON),
    ('{"header": {"protocol": 1}, "params": {}}', ErrorCode.SCHEMA),
    (goal("alpha", "nope", {}), ErrorCode.UNKNOWN_ACTION),
    (goal("beta", "add", {"a": 1, "b": 2}), ErrorCode.UNKNOWN_ACTION),
    (goal("alpha", "add", {"a": 1}), ErrorCode.MISSING_PARAM),
    (goal("alpha", "add", {"a": 1, "b": "x"}), ErrorCode.SCHEMA),
    (goal("alpha", "fail", {"code": 6}), ErrorCode.UNREACHABLE),
    ("[" * 40 + "]" * 40, ErrorCode.INVALID_JSON),
    ('{"header": {"protocol": 1, "agent_id": "alpha", "action_id": "echo"}, "params": {"x": "%s"}}'
     % ("a" * 70000), ErrorCode.INVALID_JSON),
])
def test_bad_goals_get_error_codes(text, code):
    res = ToyMember("alpha").handle_goal(text)
    assert res["header"]["error_code"] == code, res
    assert res["header"]["error_message"]
    json.dumps(res)


def test_unexpected_exception_is_contained():
    class Boom(Action):
        id = "boom"

        def execute(self, ctx):
            raise ZeroDivisionError("x")

    m = Member("m", actions=[Boom()])
    m.log.error = lambda msg: None
    res = m.handle_goal(goal("m", "boom", {}))
    assert res["header"]["error_code"] == ErrorCode.HARDWARE
    assert "ZeroDivisionError" in res["header"]["error_message"]


def test_cost_is_read_only_bid():
    hawk = Hawk()
    from rats.memory import DictMemory
    hawk.memory = DictMemory({"objects/eraser/size": [1, 1, 1]})
    code, msg, cost = hawk.handle_cost(goal("hawk", "find_obj", {"object": {"$ref": "objects/eraser"}}))
    assert (code, cost) == (0, 2.5)
    assert hawk.memory.list("objects") == ["objects/eraser/size"]
    code, msg, cost = hawk.handle_cost(goal("hawk", "nope", {}))
    assert code == ErrorCode.UNKNOWN_ACTION


def test_builtin_safe_action_calls_hook_and_registration_payload():
    hawk = Hawk()
    assert hawk.handle_goal(goal("hawk", "safe", {}))["header"]["error_code"] == 0
    assert hawk.safe == 1
    d = hawk.describe()
    assert d["member_id"] == "hawk"
    assert {a["id"] for a in d["actions"]} == {"find_obj", "safe"}
    assert d["actions"][0]["schema"]["type"] == "object"


def test_bad_member_and_action_definitions_refused():
    with pytest.raises(ValueError):
        Member("Bad-Id")

    class NoId(Action):
        pass

    with pytest.raises(ValueError):
        Member("ok", actions=[NoId()])


def test_run_action_full_pipeline_with_write_back():
    class Tag(Action):
        id = "tag"
        schema = {"type": "object", "required": ["obj"]}

        def execute(self, ctx):
            ctx.params["obj"]["seen"] = True   # changed referenced value → written back
            return {}

    _, mem = run_action(Tag(), {"obj": {"$ref": "objects/box"}}, {"objects/box": {"size": [1, 2, 3]}})
    assert mem.get("objects/box") == {"size": [1, 2, 3], "seen": True}
    with pytest.raises(RatsError) as e:
        run_action(Tag(), {"obj": {"$ref": "objects/none"}}, {})
    assert e.value.code == ErrorCode.MISSING_PARAM
