#!/usr/bin/env python3
"""rostest: fuzzing and load through ROS (issue 12 item 5) against a toy member and rats_core.

Inputs (hypothesis): goal strings (any text, JSON documents, mutated envelopes, too big / too
deep) to the member and to the core, memory paths and values to the memory services, task files
to the core's check_task/run_task. Every input must be answered — an error code or a correct
result — no node may die or hang, and the memory must be intact afterwards (a marker written
first, every acknowledged write read back, the file on disk parses). Load: N clients × M goals
against one member and W writers × M memory writes: nothing acknowledged is lost, no goal is
answered twice; p50/p99 and throughput are printed (bench/fuzz_load.py runs this suite with 10 000
inputs and 8 × 1000 goals).

Sizes (environment; CI defaults): RATS_FUZZ_EXAMPLES 350 per input kind (1050 goal strings, 350
memory writes), RATS_LOAD_CLIENTS 8, RATS_LOAD_GOALS 50, RATS_LOAD_WRITERS 4, RATS_LOAD_WRITES 50.
"""
import json
import os
import shutil
import sys
import tempfile
import threading
import time
import unittest

import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode
from rats_msgs.srv import MemoryGet, MemorySet

from rats.ros_io.client import RatsClient
from rats.errors import RatsError
from rats.protocol import encode
from ros_helpers.processes import start_group, stop_group

N = int(os.environ.get("RATS_FUZZ_EXAMPLES", "350"))
FUZZ = settings(max_examples=N, deadline=None, suppress_health_check=list(HealthCheck), database=None,
                derandomize=True)
LOAD = {k: int(os.environ.get("RATS_LOAD_" + k.upper(), d))
        for k, d in (("clients", 8), ("goals", 50), ("writers", 4), ("writes", 50))}
CODES = {int(c) for c in ErrorCode}
TERMINAL = (GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.PREEMPTED)
STATS = {"inputs": 0, "errors": {}, "ok": 0}

json_leaf = st.none() | st.booleans() | st.integers(-2**70, 2**70) | st.floats(allow_nan=True) | st.text(max_size=12)
json_values = st.recursive(json_leaf, lambda kids: st.lists(kids, max_size=4)
                           | st.dictionaries(st.text(max_size=6), kids, max_size=4), max_leaves=25)
paths = st.one_of(st.from_regex(r"[a-z0-9_]{1,6}(/[a-z0-9_]{1,6}){0,3}", fullmatch=True),
                  st.text(max_size=30))


def deep(n):
    v = 0
    for _ in range(n):
        v = [v]
    return v


class Fuzz(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_rats_fuzz")
        cls.tmp = tempfile.mkdtemp(prefix="rats_fuzz_")
        cls.memory_file = os.path.join(cls.tmp, "memory.json")
        cls.core = start_group(["rosrun", "rats", "rats_core", "_memory_file:=" + cls.memory_file],
                               os.path.join(cls.tmp, "core.log"))
        cls.client = RatsClient(connect_timeout=20.0)
        cls.mset = rospy.ServiceProxy("/rats_core/memory/set", MemorySet)
        cls.mget = rospy.ServiceProxy("/rats_core/memory/get", MemoryGet)
        rospy.wait_for_service("/rats_core/memory/set", timeout=30.0)
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            try:
                if "alpha" in cls.client.call("rats_core", "members", {}, timeout=5.0)["members"]:
                    break
            except RatsError:
                pass
            time.sleep(0.2)
        assert cls.mset(path="fuzz/marker", json='"intact"').error_code == 0

    @classmethod
    def tearDownClass(cls):
        stop_group(cls.core, 10.0)
        print("fuzz: %d inputs, %d answered with a result, error codes %s"
              % (STATS["inputs"], STATS["ok"], json.dumps(STATS["errors"], sort_keys=True)), file=sys.stderr)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    # ---- helpers ------------------------------------------------------------------------------
    def answered(self, member, text):
        """Send a raw goal string; it must end with a parseable envelope carrying a known code."""
        STATS["inputs"] += 1
        status, result = self.client.send_text(member, text, timeout=20.0)
        self.assertIn(status, TERMINAL)
        env = json.loads(result)
        code = env["header"]["error_code"]
        self.assertIn(code, CODES)
        self.assertEqual(code == 0, status == GoalStatus.SUCCEEDED)
        if code:
            self.assertTrue(env["header"].get("error_message"), "error %d without a message" % code)
            STATS["errors"][str(code)] = STATS["errors"].get(str(code), 0) + 1
        else:
            STATS["ok"] += 1
        return env

    def alive(self):
        self.assertIn("alpha", self.client.call("rats_core", "members", {}, timeout=10.0)["members"])
        self.assertEqual(self.client.call("alpha", "echo", {"ping": 1}, timeout=10.0), {"ping": 1})
        self.assertIsNone(self.core.poll(), "rats_core died")

    # ---- goals --------------------------------------------------------------------------------
    @FUZZ
    @given(st.one_of(st.text(max_size=300), json_values.map(json.dumps)), st.sampled_from(["alpha", "rats_core"]))
    def test_1_any_goal_text(self, text, member):
        self.answered(member, text)

    @FUZZ
    @given(st.sampled_from(["echo", "add", "sleep", "fail", "count", "nope", "safe", "members", "check_task"]),
           st.dictionaries(st.sampled_from(["a", "b", "seconds", "code", "task", "store", "x"]), json_values, max_size=4),
           st.one_of(st.just({}), st.dictionaries(st.sampled_from(["protocol", "agent_id", "action_id", "goal_id",
                                                                    "error_code"]), json_values, max_size=3)),
           st.sampled_from(["alpha", "rats_core"]))
    def test_2_mutated_envelopes(self, action, params, header_noise, member):
        if isinstance(params.get("seconds"), (int, float)) and not isinstance(params["seconds"], bool):
            params["seconds"] = min(abs(params["seconds"]), 0.05) if params["seconds"] == params["seconds"] else 0.0
        doc = make_envelope(member, action, params)
        doc["header"].update(header_noise)
        try:
            text = json.dumps(doc)
        except (TypeError, ValueError):
            return
        env = self.answered(member, text)
        if (member == "alpha" and action == "echo" and not header_noise and env["header"]["error_code"] == 0):
            self.assertEqual(env["params"], json.loads(json.dumps(params)))
        if (member == "alpha" and action == "add" and not header_noise and env["header"]["error_code"] == 0
                and "store" not in params):
            self.assertEqual(env["params"]["sum"], params["a"] + params["b"])

    def test_3_too_big_and_too_deep(self):
        for text in (encode(make_envelope("alpha", "echo", {"deep": deep(20)})),
                     json.dumps(make_envelope("alpha", "echo", {"deep": deep(40)})),
                     json.dumps(make_envelope("alpha", "echo", {"big": "x" * (70 * 1024)}))):
            env = self.answered("alpha", text)
            if len(text) > 64 * 1024 or '"deep"' in text and text.count("[") > 32:
                self.assertNotEqual(env["header"]["error_code"], 0)
        self.alive()

    # ---- memory and task files ----------------------------------------------------------------
    @FUZZ
    @given(paths, json_values)
    def test_4_memory_paths_and_values(self, path, value):
        STATS["inputs"] += 1
        try:
            text = json.dumps(value)
        except ValueError:
            text = "not json"
        r = self.mset(path=path, json=text)
        if r.error_code == 0:
            got = self.mget(path=path)
            self.assertEqual(got.error_code, 0)
            self.assertEqual(json.loads(got.json), json.loads(text))
        else:
            self.assertIn(r.error_code, CODES)
            self.assertTrue(r.error_message)

    @FUZZ
    @given(st.one_of(st.text(max_size=200),
                     st.fixed_dictionaries({"task": st.text(max_size=8)},
                                           optional={"steps": st.lists(st.dictionaries(
                                               st.sampled_from(["agent", "action", "params", "serial", "parallel",
                                                                "try", "retry", "handover", "name", "timeout"]),
                                               json_values, max_size=3), max_size=3)}).map(json.dumps)),
           st.sampled_from(["check_task", "run_task"]))
    def test_5_task_files(self, task_text, action):
        self.answered("rats_core", encode(make_envelope("rats_core", action, {"task": task_text})))

    # ---- load ---------------------------------------------------------------------------------
    def test_6_load_goals_and_memory_writes(self):
        lat, errors, answered = [], [], {}
        lock = threading.Lock()

        def goals(ci):
            c = RatsClient(connect_timeout=20.0)
            for i in range(LOAD["goals"]):
                t0 = time.monotonic()
                try:
                    r = c.call("alpha", "add", {"a": ci, "b": i}, timeout=30.0)
                    ok = r["sum"] == ci + i
                except RatsError as e:
                    ok, r = False, str(e)
                with lock:
                    lat.append(time.monotonic() - t0)
                    answered[(ci, i)] = answered.get((ci, i), 0) + 1
                    if not ok:
                        errors.append((ci, i, r))

        def writes(wi):
            for i in range(LOAD["writes"]):
                r = self.mset(path="load/w%d/v%d" % (wi, i), json=json.dumps({"w": wi, "i": i}))
                if r.error_code:
                    with lock:
                        errors.append(("write", wi, i, r.error_message))

        t0 = time.monotonic()
        threads = [threading.Thread(target=goals, args=(c,)) for c in range(LOAD["clients"])]
        threads += [threading.Thread(target=writes, args=(w,)) for w in range(LOAD["writers"])]
        for t in threads:
            t.start()
        for t in threads:
            t.join(600.0)
        wall = time.monotonic() - t0
        self.assertFalse(any(t.is_alive() for t in threads), "a load thread hung")
        self.assertEqual(errors, [])
        self.assertEqual(len(answered), LOAD["clients"] * LOAD["goals"])
        self.assertTrue(all(n == 1 for n in answered.values()))
        for w in range(LOAD["writers"]):        # nothing acknowledged is lost
            for i in range(LOAD["writes"]):
                got = self.mget(path="load/w%d/v%d" % (w, i))
                self.assertEqual(got.error_code, 0)
                self.assertEqual(json.loads(got.json), {"w": w, "i": i})
        lat.sort()
        n = len(lat)
        print("load: %d clients x %d goals + %d writers x %d writes in %.1f s: goals p50 %.1f ms, p99 %.1f ms, "
              "%.0f goals/s" % (LOAD["clients"], LOAD["goals"], LOAD["writers"], LOAD["writes"], wall,
                                1e3 * lat[n // 2], 1e3 * lat[min(n - 1, int(0.99 * n))], n / wall), file=sys.stderr)

    def test_7_everything_alive_and_memory_intact(self):
        self.alive()
        self.assertEqual(json.loads(self.mget(path="fuzz/marker").json), "intact")
        with open(self.memory_file) as f:
            on_disk = json.load(f)
        self.assertIn("fuzz", json.dumps(on_disk))


if __name__ == "__main__":
    rostest.rosrun("rats", "test_fuzz", Fuzz, sys.argv)
