"""Hypothesis fuzzing of goal strings through the pure parse/validate path (≥ 1000 examples)."""
import json

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from rats.errors import RatsError
from rats.protocol import encode, parse_message, value_depth
from rats.toy import ToyMember
from rats_msgs.envelope import make_envelope, nesting_depth_exceeds
from rats_msgs.error_codes import ErrorCode

FUZZ = settings(max_examples=1000, deadline=None, suppress_health_check=list(HealthCheck), database=None)
MEMBER = ToyMember("alpha")
ALLOWED = {ErrorCode.INVALID_JSON, ErrorCode.SCHEMA, ErrorCode.UNKNOWN_ACTION, ErrorCode.MISSING_PARAM,
           ErrorCode.PRECONDITION, ErrorCode.OK}

json_values = st.recursive(st.none() | st.booleans() | st.integers() | st.floats(allow_nan=False) | st.text(max_size=8),
                           lambda kids: st.lists(kids, max_size=4) | st.dictionaries(st.text(max_size=5), kids, max_size=4),
                           max_leaves=20)


@FUZZ
@given(st.text(max_size=200))
def test_any_text_gets_an_error_code_never_an_exception(text):
    try:
        parse_message(text)
    except RatsError as e:
        assert e.code in (ErrorCode.INVALID_JSON, ErrorCode.SCHEMA)
    res = MEMBER.handle_goal(text)
    assert res["header"]["error_code"] in ALLOWED
    json.dumps(res)


@FUZZ
@given(st.dictionaries(st.sampled_from(["header", "params", "x"]), json_values, max_size=3),
       st.sampled_from(["echo", "add", "nope", "Bad"]))
def test_structured_goals(doc, action):
    if isinstance(doc.get("header"), dict):
        doc["header"].update({"protocol": 1, "agent_id": "alpha", "action_id": action})
    text = json.dumps(doc)
    res = MEMBER.handle_goal(text)
    code = res["header"]["error_code"]
    assert code in ALLOWED
    if code == 0:
        assert action in ("echo", "add")


@FUZZ
@given(st.integers(min_value=1, max_value=60), st.sampled_from(["[", "{\"a\":"]))
def test_nesting_limit(depth, opener):
    closer = "]" if opener == "[" else "}"
    inner = opener * depth + "1" + closer * depth
    text = '{"header": {"protocol": 1, "agent_id": "alpha", "action_id": "echo"}, "params": {"p": %s}}' % inner
    res = MEMBER.handle_goal(text)
    if depth + 2 > 32:
        assert res["header"]["error_code"] == ErrorCode.INVALID_JSON
    else:
        assert res["header"]["error_code"] == 0
        assert value_depth(json.loads(text)) == depth + 2


@FUZZ
@given(json_values)
def test_depth_scan_agrees_with_decoded_depth(value):
    text = json.dumps(value)
    assert nesting_depth_exceeds(text, 3) == (value_depth(value) > 3)


def test_round_trip_encode_parse():
    env = make_envelope("alpha", "echo", {"k": [1, 2, {"z": "\"]}"}]}, goal_id="g")
    assert parse_message(encode(env)) == env
