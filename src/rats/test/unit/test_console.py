"""The ``rats`` console's commands without ROS: its I/O (``io``) is a fake that records what the
commands ask (the ROS one, rats.ros_io.console.ConsoleIO, runs in test/rostest/framework.test)."""
import json

from rats import RatsError
from rats.console import main
from rats_msgs.error_codes import ErrorCode


class FakeClient:
    def __init__(self, io):
        self.io = io

    def call(self, member, action, params, timeout=None, feedback_cb=None):
        self.io.calls.append((member, action, params, timeout))
        answer = self.io.answers[(member, action)]
        if isinstance(answer, RatsError):
            raise answer
        return answer


class FakeMemory(dict):
    def get(self, path, default=None):
        return self[path]

    def set(self, path, value):
        self[path] = value


class FakeIO:
    def __init__(self, answers=None):
        self.answers = answers or {}
        self.calls, self.events = [], []
        self.mem = FakeMemory()

    def init(self):
        self.events.append("init")

    def client(self):
        return FakeClient(self)

    def memory(self):
        return self.mem

    def shutdown(self):
        self.events.append("shutdown")


def test_usage_errors_end_before_ros(capsys):
    io = FakeIO()
    assert main(io, ["memory", "get"]) == 2
    assert "needs a PATH" in capsys.readouterr().err and io.events == []


def test_members_asks_the_core_and_prints_the_registry(capsys):
    reg = {"epoch": "e1", "members": {"alpha": {"alive": True, "busy": False, "pid": 7, "host": "h",
                                                "actions": {"echo": {}, "safe": {}}, "tasks": {}}}}
    io = FakeIO({("rats_core", "members"): reg})
    assert main(io, ["members"]) == 0
    out = capsys.readouterr().out
    assert "core epoch e1, 1 member" in out and "alpha" in out and "echo, safe" in out
    assert io.calls == [("rats_core", "members", {}, 10)] and io.events == ["init", "shutdown"]


def test_a_rats_error_is_exit_1_with_the_code_name(capsys):
    io = FakeIO({("rats_core", "members"): RatsError(ErrorCode.UNKNOWN_ACTION, "no RATS member serves /rats_core/rats")})
    assert main(io, ["members"]) == 1
    err = capsys.readouterr().err
    assert "UNKNOWN_ACTION" in err and "no RATS core is running" in err
    assert io.events == ["init", "shutdown"]


def test_call_checks_its_params_and_memory_set_parses_json(capsys):
    io = FakeIO({("alpha", "echo"): {"a": 1}})
    assert main(io, ["call", "alpha", "echo", "--params", "[1]"]) == 1
    assert "SCHEMA" in capsys.readouterr().err and io.calls == []
    assert main(io, ["call", "alpha", "echo", "--params", '{"a": 1}', "-q"]) == 0
    assert json.loads(capsys.readouterr().out) == {"a": 1}
    assert main(io, ["memory", "set", "objects/x", "[1, 2]"]) == 0
    assert io.mem == {"objects/x": [1, 2]}
