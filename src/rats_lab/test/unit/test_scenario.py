"""Unit (no master): the tidy-up driver against fakes of the core client and memory; the
failure classes; the report picture from a canned report."""
import json
import math
import os

import pytest
import yaml

from rats import RatsError
from rats_lab import scenario
from rats_msgs.error_codes import ErrorCode

HERE = os.path.dirname(os.path.abspath(__file__))
TASK = os.path.join(HERE, "..", "..", "tasks", "tidy_up.yaml")
LAB_YAML = os.path.join(HERE, "..", "..", "..", "lab_sim", "config", "lab.yaml")
LAB = {"object": {"name": "eraser", "size": [0.06, 0.018, 0.012], "target": {"xy": [1.75, 3.45], "yaw": 0.0},
                  "hsv_min": [310, 0.45, 0.55], "hsv_max": [350, 1.0, 1.0]},
       "room": {"size": [5.0, 4.0]}, "table": {"center": [2.0, 3.55], "size": [0.8, 0.6], "height": 0.4},
       "robots": {"rose": {"base": {"xyz": [1.6, 1.2, 0.0], "yaw": math.pi}},
                  "dummy": {"arm_base": {"xyz": [2.0, 3.45, 0.4], "yaw": -math.pi / 2}}}}
HANDOVER = {"variant": "give", "giver": "rose", "receiver": "dummy", "k": 4, "j": 2, "t": 20.5, "iota": 0.0004,
            "t_parts": {"move_A": 3.0, "negotiation": 9.0},
            "negotiation": {"point": [2.0, 2.9, 0.55], "rounds": [
                {"round": 1, "mobile_xy": [1.25, 1.3], "accept": False, "proposal": {"xyz": [2.0, 3.0, 0.6]}},
                {"round": 2, "mobile_xy": [1.8, 2.6], "accept": True, "proposal": {"xyz": [2.0, 2.9, 0.55]}}]}}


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
        sub = {p[len(path) + 1:]: v for p, v in self.data.items() if p.startswith(path + "/")}
        if sub:
            return sub
        raise KeyError(path)


class FakeClient:
    """The core: runs the task file's steps by emitting the core's step feedback and writing what
    the members would; ``fail_at``: (step name, RatsError) ends the task there."""

    def __init__(self, memory, clock, found_xy=(1.01, 1.30), registered=scenario.MEMBERS, fail_at=None):
        self.memory, self.clock, self.found_xy, self.registered, self.fail_at = memory, clock, found_xy, registered, fail_at
        self.calls = []

    def call(self, member, action, params=None, timeout=None, feedback_cb=None):
        self.calls.append((member, action))
        if action == "members":
            return {"members": {m: {} for m in self.registered}}
        task = yaml.safe_load(params["task"])
        assert self.memory.data["objects/eraser/size"] == [0.06, 0.018, 0.012]
        assert self.memory.data["objects/eraser/target"] == {"frame": "map", "x": 1.75, "y": 3.45, "yaw": 0.0}
        results = {"find": {"position": {"frame": "map", "xyz": [*self.found_xy, 0.006], "yaw": 0.3}},
                   "drive": {"x": 1.39, "y": 1.3, "moves": 2, "distance": 0.25, "odom_error": [0.012, -0.031],
                             "legs": [[1.39, 1.3]]},
                   "pickup": {"attempts": 2, "held_by": "rose"},
                   "place": {"xyz": [1.751, 3.449, 0.406], "yaw": 0.01, "frame": "map"}}
        for s in task["steps"]:
            name = s["name"]
            if "handover" in s:
                for agent, act in (("rose", "arm_base"), ("rose", "move_base"), ("dummy", "handover_prepare")):
                    self._step(feedback_cb, agent, act)
                if self.fail_at and self.fail_at[0] == name:
                    raise self.fail_at[1]
                self.memory.set("handover/log/0", HANDOVER)
                continue
            self._step(feedback_cb, s["agent"], s["action"], fail=self.fail_at and self.fail_at[0] == name)
            if "store" in s:
                self.memory.set(s["store"], results[name])
        return {"handovers": [HANDOVER]}

    def _step(self, cb, agent, action, fail=False):
        cb({"params": {"progress": 0.1, "message": "step %s/%s started" % (agent, action)}})
        self.clock.t += 2.0
        if fail:
            raise self.fail_at[1]
        cb({"params": {"progress": 0.2, "message": "step %s/%s done" % (agent, action)}})


class Clock:
    t = 100.0

    def __call__(self):
        return self.t


def run(fail_at=None, variant=None, truth1=(1.752, 3.452, 0.406, 0.02), mem=None):
    mem = mem if mem is not None else FakeMemory()
    clock = Clock()
    client = FakeClient(mem, clock, fail_at=fail_at)
    report = scenario.run(LAB, client, mem, ground_truth=lambda: (1.0, 1.3), log=lambda *_: None, variant=variant,
                          object_truth=lambda: truth1, clock=clock, sim_time=clock,
                          paths=lambda: {"rose_true": [[0, 1.6, 1.2], [1, 1.4, 1.3]], "rose_estimate": [[0, 1.6, 1.2]]})
    return report, mem


def test_the_task_file_is_the_tidy_up():
    from rats.task import Handover, load_task_text
    t = load_task_text(open(TASK).read())
    steps = t.steps()
    assert [getattr(s, "action", "handover") for s in steps] == ["find_obj", "drive_to_object", "pickup", "handover",
                                                               "place"]
    h = [s for s in steps if isinstance(s, Handover)][0]
    assert (h.giver, h.receiver) == ("rose", "dummy")
    assert h.variant == {"$ref": "scenario/variant", "default": "give"}
    place = steps[-1]
    assert place.agent == "dummy" and place.params["x"] == {"$ref": "objects/eraser/target/x"}
    assert [n for n, _, _ in scenario.task_steps(open(TASK).read())] == ["find", "drive", "pickup", "handover", "place"]


def test_success_report_rows_times_and_metrics():
    mem = FakeMemory({"objects/eraser/position": "stale", "scenario/x": 1, "scenario/variant": "take"})
    report, mem = run(mem=mem)
    assert report["ok"], scenario.format_report(report)
    assert "scenario/x" not in mem.data and "scenario/variant" not in mem.data   # the task file's default
    mx = report["metrics"]
    assert mx["result"] == "ok" and mx["error_code"] == 0 and mx["variant"] == "give"
    assert mx["gamma_m"] == pytest.approx(0.01, abs=1e-4)
    assert mx["eta"] == [0.012, -0.031] and mx["k_pickup"] == 2
    assert (mx["k"], mx["j"], mx["iota_m"]) == (4, 2, 0.0004)
    assert mx["final_error_m"] == pytest.approx(math.hypot(0.002, 0.002), abs=1e-4)
    assert mx["t_s"] > 0 and mx["t_sim_s"] == mx["t_s"]
    assert set(mx) >= {"variant", "result", "error_code", "error_message", "gamma_m", "eta", "k_pickup", "j", "k",
                       "iota_m", "t_s", "t_sim_s", "t_parts", "final_error_m"}
    rows = {r["step"]: r for r in report["steps"]}
    assert [r["step"] for r in report["steps"]] == ["object", "find", "drive", "pickup", "handover", "place", "truth"]
    assert rows["find"]["t_s"] == pytest.approx(2.0) and rows["pickup"]["t_s"] == pytest.approx(2.0)
    assert rows["handover"]["t_s"] == pytest.approx(6.0)     # its three member calls
    assert "gamma 1.0 cm" in rows["find"]["detail"] and "k 4" in rows["handover"]["detail"]
    assert rows["truth"]["ok"] is True
    text = scenario.format_report(report)
    assert "SUCCESS" in text and "k 4, j 2" in text and "final error 0.3 cm" in text
    json.loads(scenario.to_json(report))


def test_variant_is_written_for_the_handover_step():
    report, mem = run(variant="rendezvous")
    assert mem.data["scenario/variant"] == "rendezvous"
    with pytest.raises(ValueError):
        run(variant="throw")


@pytest.mark.parametrize("step,error,cls", [
    ("pickup", RatsError(ErrorCode.PICKUP_FAILED, "steps[2] (pickup: rose/pickup): rose pickup: objects/eraser not "
                         "picked after 10 attempt(s) (out of reach); arm in candle"), "fail1"),
    ("drive", RatsError(ErrorCode.UNREACHABLE, "steps[1] (drive: rose/drive_to_object): no spot"), "fail1"),
    ("handover", RatsError(ErrorCode.NEGOTIATION_FAILED, "handover negotiation between dummy and rose: 10 rounds"), "fail2"),
    ("handover", RatsError(ErrorCode.HANDOVER_FAILED, "handover: the receiver dummy closed on nothing"), "fail3"),
    ("place", RatsError(ErrorCode.UNREACHABLE, "steps[4] (place: dummy/place): out of reach"), "fail3"),
])
def test_failures_are_reported_with_their_class_not_raised(step, error, cls):
    report, _ = run(fail_at=(step, error), truth1=(1.0, 1.3, 0.006, 0.3))
    mx = report["metrics"]
    assert not report["ok"]
    assert mx["result"] == cls and mx["error_code"] == int(error.code) and mx["error_message"] == error.message
    rows = {r["step"]: r for r in report["steps"]}
    assert rows[step]["ok"] is False
    names = [r["step"] for r in report["steps"]]
    after = names[names.index(step) + 1:-1]
    assert all(rows[n]["ok"] is None for n in after)
    assert rows["truth"]["ok"] is False
    if error.code == ErrorCode.PICKUP_FAILED:
        assert mx["k_pickup"] == 10
    assert "FAILURE (%s)" % cls in scenario.format_report(report)


def test_failure_class():
    fc = scenario.failure_class
    assert fc(0, "") == "ok"
    assert fc(21, "") == "fail1" and fc(22, "pickup") == "fail2" and fc(23, "place") == "fail3"
    assert fc(ErrorCode.TIMEOUT, "steps[0] (find: hawk/find_obj): no result") == "fail1"
    assert fc(ErrorCode.HARDWARE, "handover") == "fail3"
    assert fc(ErrorCode.TIMEOUT, "something else") is None


def test_missing_member_times_out_with_its_name():
    mem = FakeMemory()
    with pytest.raises(TimeoutError, match="rose, dummy"):
        scenario.run(LAB, FakeClient(mem, Clock(), registered=("hawk", "eye", "signal_light")), mem, timeout=1.0,
                     log=lambda *_: None)


def test_lab_target_is_a_free_spot_on_dummys_table_in_reach():
    import numpy as np
    import rats_ik
    cfg = yaml.safe_load(open(LAB_YAML))
    t = scenario.object_target(cfg)
    tab, obj = cfg["table"], cfg["object"]
    l, w, h = obj["size"]
    (cx, cy), (sx, sy) = tab["center"], tab["size"]
    r = 0.5 * math.hypot(l, w)
    assert cx - sx / 2 + r < t["x"] < cx + sx / 2 - r and cy - sy / 2 + r < t["y"] < cy + sy / 2 - r
    lamp = cfg["lamp"]
    assert math.hypot(t["x"] - lamp["xyz"][0], t["y"] - lamp["xyz"][1]) > lamp["radius"] + r + 0.05
    d = cfg["robots"]["dummy"]["arm_base"]
    B = rats_ik.pose(*d["xyz"], 0.0, 0.0, d["yaw"])
    assert math.hypot(t["x"] - d["xyz"][0], t["y"] - d["xyz"][1]) > 0.12      # clear of Dummy's own base
    # Dummy reaches it gripper down (both ways round) 4 cm above and at the release height
    for psi in (t["yaw"], t["yaw"] + math.pi):
        ok = 0
        for dz in (0.04, 0.0):
            T = np.linalg.inv(B) @ rats_ik.pose(t["x"], t["y"], d["xyz"][2] + h / 2 - 0.003 + dz, 0.0, math.pi, psi)
            try:
                rats_ik.plan(rats_ik.CANDLE, [T])
                ok += 1
            except rats_ik.UnreachableError:
                pass
        assert ok == 2, psi


def test_report_picture_from_a_canned_report(tmp_path):
    from rats_lab import report_plot
    report, _ = run()
    out = report_plot.draw(json.loads(scenario.to_json(report)), str(tmp_path / "r.png"))
    assert os.path.getsize(out) > 20000
    import matplotlib.image
    img = matplotlib.image.imread(out)
    assert img.shape[0] > 400 and img.shape[1] > 600 and img[..., :3].std() > 0.05    # not blank
    # a failed run's picture is drawn too (fewer layers)
    report, _ = run(fail_at=("pickup", RatsError(ErrorCode.PICKUP_FAILED, "x")))
    report_plot.draw(report, str(tmp_path / "f.png"))
    assert os.path.getsize(str(tmp_path / "f.png")) > 10000
