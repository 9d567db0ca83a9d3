"""Unit (no master): every generated message imports; brics_actuator is wire-identical to upstream;
the error-code table and its doc agree; the envelope schema is a valid schema."""
import json
import os
import re

import jsonschema
import pytest

import brics_actuator.msg as brics
import rats_msgs
from rats_msgs import echo_server
from rats_msgs.error_codes import ErrorCode

# md5sums of the upstream brics_actuator messages (as in the upstream generated headers).
UPSTREAM_MD5 = {
    "CartesianPose": "0fe287468091771914ed98dea2d2a5a5",
    "CartesianTwist": "e86336d0ca57e442a1f55b8cb29e1a22",
    "CartesianVector": "fd973c0064b8c462dbcc9784beb041ca",
    "CartesianWrench": "9db8d24ea10e69de8feff86a9b0fa93d",
    "JointAccelerations": "f904d45aa2c1d97ea9e99a3ba4e3610e",
    "JointConstraint": "f77db04949b26b64f80564df22f00ecb",
    "JointImpedances": "14fdbb76121290f17525acd99e7242c6",
    "JointPositions": "2b7638f5c85f5257bef140a00cd0eec3",
    "JointTorques": "75ccec429fa95e6b178bb9f3d06583e1",
    "JointValue": "c8dad5a006889ad7de711a684999f0c6",
    "JointVelocities": "9786afc900be50b3ba4113fcb65c9363",
    "Poison": "b16420a6fd4cc18f64b776ee10e98bb0",
}
LAYOUT = {
    "Poison": [("originator", "string"), ("description", "string"), ("qos", "float32")],
    "JointValue": [("timeStamp", "time"), ("joint_uri", "string"), ("unit", "string"), ("value", "float64")],
    "JointPositions": [("poisonStamp", "brics_actuator/Poison"), ("positions", "brics_actuator/JointValue[]")],
    "JointVelocities": [("poisonStamp", "brics_actuator/Poison"), ("velocities", "brics_actuator/JointValue[]")],
    "JointTorques": [("poisonStamp", "brics_actuator/Poison"), ("torques", "brics_actuator/JointValue[]")],
    "JointAccelerations": [("poisonStamp", "brics_actuator/Poison"),
                           ("accelerations", "brics_actuator/JointValue[]")],
    "JointImpedances": [("poisonStamp", "brics_actuator/Poison"), ("dampings", "brics_actuator/JointValue[]"),
                        ("stiffnesses", "brics_actuator/JointValue[]")],
    "JointConstraint": [("type", "string"), ("value", "brics_actuator/JointValue")],
    "CartesianVector": [("unit", "string"), ("x", "float64"), ("y", "float64"), ("z", "float64")],
    "CartesianPose": [("timeStamp", "time"), ("poisonStamp", "brics_actuator/Poison"), ("base_frame_uri", "string"),
                      ("target_frame_uri", "string"), ("position", "brics_actuator/CartesianVector"),
                      ("orientation", "geometry_msgs/Quaternion")],
    "CartesianTwist": [("timeStamp", "time"), ("poisonStamp", "brics_actuator/Poison"),
                       ("base_frame_uri", "string"), ("target_frame_uri", "string"),
                       ("translation", "brics_actuator/CartesianVector"),
                       ("rotation", "brics_actuator/CartesianVector")],
    "CartesianWrench": [("timeStamp", "time"), ("poisonStamp", "brics_actuator/Poison"),
                        ("base_frame_uri", "string"), ("target_frame_uri", "string"),
                        ("force", "brics_actuator/CartesianVector"), ("torque", "brics_actuator/CartesianVector")],
}


def test_brics_has_all_twelve_upstream_messages():
    assert set(LAYOUT) == set(UPSTREAM_MD5) and len(UPSTREAM_MD5) == 12


@pytest.mark.parametrize("name", sorted(LAYOUT))
def test_brics_layout(name):
    cls = getattr(brics, name)
    assert list(zip(cls.__slots__, cls._slot_types)) == LAYOUT[name]
    assert cls._type == "brics_actuator/" + name


@pytest.mark.parametrize("name", sorted(UPSTREAM_MD5))
def test_brics_md5_matches_upstream(name):
    assert getattr(brics, name)._md5sum == UPSTREAM_MD5[name]


def test_every_rats_message_imports():
    import rats_msgs.msg as m
    import rats_msgs.srv as s
    for name in ["RatsAction", "RatsGoal", "RatsResult", "RatsFeedback", "RatsActionGoal",
                 "MemoryChange", "Heartbeat"]:
        assert hasattr(m, name), name
    for name in ["Register", "Unregister", "MemoryGet", "MemorySet", "MemoryDelete", "MemoryList", "Cost"]:
        srv = getattr(s, name)
        assert srv._request_class and srv._response_class
    assert m.RatsGoal.__slots__ == ["json"] and m.RatsResult.__slots__ == ["json"]
    assert m.RatsFeedback.__slots__ == ["json"]


def test_error_code_doc_matches_module():
    doc = os.path.join(os.path.dirname(__file__), "..", "..", "doc", "error_codes.md")
    rows = re.findall(r"^\|\s*(\d+)\s*\|\s*([A-Z_]+)\s*\|", open(doc).read(), re.M)
    assert {int(c): n for c, n in rows} == {c.value: c.name for c in ErrorCode}
    assert ErrorCode.UNREACHABLE == 6 and ErrorCode.HANDOVER_FAILED == 23
    assert rats_msgs.describe(6).startswith("UNREACHABLE (6)")
    assert "UNKNOWN_CODE" in rats_msgs.describe(99)


def test_envelope_schema_is_valid_and_strict():
    schema = rats_msgs.envelope_schema()
    jsonschema.Draft202012Validator.check_schema(schema)
    v = jsonschema.Draft202012Validator(schema)
    good = {"header": {"protocol": 1, "agent_id": "rose", "action_id": "pickup"}, "params": {}}
    assert v.is_valid(good)
    assert not v.is_valid({"header": good["header"], "params": []})  # params is an object (SPEC §10)
    assert not v.is_valid({"header": dict(good["header"], protocol=2), "params": {}})
    assert not v.is_valid({"header": dict(good["header"], agent_id="Rose!"), "params": {}})


def test_echo_answer_codes():
    ok = echo_server.answer(json.dumps({"header": {"protocol": 1, "agent_id": "echo", "action_id": "x"},
                                        "params": {"k": 1}}))
    assert ok["header"]["error_code"] == 0 and ok["params"] == {"k": 1}
    assert echo_server.answer("{not json")["header"]["error_code"] == ErrorCode.INVALID_JSON
    assert echo_server.answer('{"params": {}}')["header"]["error_code"] == ErrorCode.SCHEMA
    big = '{"header": {}, "params": {"x": "%s"}}' % ("a" * rats_msgs.MAX_MESSAGE_BYTES)
    assert echo_server.answer(big)["header"]["error_code"] == ErrorCode.INVALID_JSON


def test_echo_refuses_nesting_deeper_than_the_limit():
    def goal(depth):   # the envelope is 2 levels, params/p adds the rest
        inner = "[" * (depth - 2) + "1" + "]" * (depth - 2)
        return '{"header": {"protocol": 1, "agent_id": "echo", "action_id": "x"}, "params": {"p": %s}}' % inner
    assert echo_server.answer(goal(rats_msgs.MAX_NESTING_DEPTH))["header"]["error_code"] == 0
    deep = echo_server.answer(goal(rats_msgs.MAX_NESTING_DEPTH + 1))["header"]
    assert deep["error_code"] == ErrorCode.INVALID_JSON and "nest" in deep["error_message"]
