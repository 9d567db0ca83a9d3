"""Unit (no master): the scenario driver against fakes of the core client and memory."""
import pytest

from rats_lab import scenario

LAB = {"object": {"name": "eraser", "size": [0.06, 0.018, 0.012],
                  "hsv_min": [310, 0.45, 0.55], "hsv_max": [350, 1.0, 1.0]}}


class FakeMemory:
    def __init__(self, data=None):
        self.data = dict(data or {})

    def list(self, prefix):
        return [p for p in self.data if p == prefix or p.startswith(prefix + "/")]

    def delete(self, path):
        del self.data[path]

    def set(self, path, value):
        self.data[path] = value

    def get(self, path):
        if path in self.data:
            return self.data[path]
        raise KeyError(path)


class FakeClient:
    def __init__(self, memory, found_xy=(1.01, 1.30), registered=("hawk", "eye", "rose"), fail=False):
        self.memory, self.found_xy, self.registered, self.fail = memory, found_xy, registered, fail
        self.calls = []

    def call(self, member, action, params=None, timeout=None):
        self.calls.append((member, action))
        if action == "members":
            return {"members": {m: {} for m in self.registered}}
        if self.fail:
            raise RuntimeError("hawk/find_obj: PRECONDITION (5): not found")
        assert "hawk" in params["task"] and "find_obj_near" in params["task"]
        assert self.memory.data["objects/eraser/size"] == [0.06, 0.018, 0.012]
        self.memory.set("objects/eraser/position", {"frame": "map", "xyz": [*self.found_xy, 0.006]})
        self.memory.set("scenario/eye_result", {"position": {"frame": "rose/arm_link_0", "yaw": 0.3,
                                                             "xyz": [0.456, -0.1, -0.138]}})
        return {}


def test_success_writes_object_data_and_reports_error():
    mem = FakeMemory({"objects/eraser/position": "stale", "scenario/x": 1})
    report = scenario.run(LAB, FakeClient(mem), mem, ground_truth=lambda: (1.0, 1.3), log=lambda *_: None,
                          eye_truth=lambda: (0.457, -0.1, -0.138))
    assert report["ok"]
    eye = [r for r in report["steps"] if r["step"].startswith("3 ")][0]
    assert eye["ok"] and eye["error_m"] == pytest.approx(0.001)
    assert mem.data["objects/eraser/color"] == {"hsv_min": [310.0, 0.45, 0.55], "hsv_max": [350.0, 1.0, 1.0]}
    assert "scenario/x" not in mem.data
    hawk = [r for r in report["steps"] if r["step"].startswith("2 ")][0]
    assert hawk["error_m"] == pytest.approx(0.01)
    assert "SUCCESS" in scenario.format_report(report)


def test_hawk_far_from_truth_fails():
    mem = FakeMemory()
    report = scenario.run(LAB, FakeClient(mem, found_xy=(1.2, 1.3)), mem, ground_truth=lambda: (1.0, 1.3),
                          log=lambda *_: None)
    assert not report["ok"] and [r for r in report["steps"] if r["step"].startswith("2 ")][0]["ok"] is False


def test_failed_task_is_reported_not_raised():
    mem = FakeMemory()
    report = scenario.run(LAB, FakeClient(mem, fail=True), mem, log=lambda *_: None)
    assert not report["ok"]
    task = [r for r in report["steps"] if r["step"].startswith("task")][0]
    assert task["ok"] is False and "PRECONDITION" in task["detail"]


def test_missing_member_times_out_with_its_name():
    mem = FakeMemory()
    with pytest.raises(TimeoutError, match="eye, rose"):
        scenario.run(LAB, FakeClient(mem, registered=("hawk",)), mem, timeout=1.0, log=lambda *_: None)
