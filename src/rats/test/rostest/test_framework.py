#!/usr/bin/env python3
"""rostest: the RATS framework end to end with two toy members (alpha, beta) and rats_core.

The test owns rats_core (and any extra member it starts): it starts them with subprocess,
kills them by process group and restarts them. Every wait is bounded.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import actionlib
import rospy
import rostest
from actionlib_msgs.msg import GoalStatus
from rats_msgs.msg import RatsAction, RatsGoal
from rats_msgs.srv import MemoryGet, MemorySet

from rats import RatsError
from rats.ros_io.client import RatsClient
from ros_helpers.processes import start_group, stop_group
from rats_msgs.error_codes import ErrorCode

PROCS = []


def start(args, log):
    p = start_group(args, log)
    PROCS.append(p)
    return p


def wait_for(pred, timeout, period=0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        try:
            v = pred()
            if v:
                return v
        except RatsError:
            pass
        time.sleep(period)
    return None


class Framework(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_rats_framework")
        cls.tmp = tempfile.mkdtemp(prefix="rats_test_")
        cls.memory_file = os.path.join(cls.tmp, "memory.json")
        cls.client = RatsClient(connect_timeout=10.0)
        cls.core = None
        cls.start_core()

    @classmethod
    def tearDownClass(cls):
        for p in PROCS:
            stop_group(p, 10.0)
        shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def start_core(cls):
        cls.core = start(["rosrun", "rats", "rats_core", "_memory_file:=" + cls.memory_file],
                         os.path.join(cls.tmp, "core-%d.log" % len(PROCS)))

    def registry(self):
        return self.client.call("rats_core", "members", {}, timeout=5.0)

    def both_registered(self, epoch=None):
        reg = self.registry()
        ok = {"alpha", "beta"} <= set(reg["members"]) and all(reg["members"][m]["alive"] for m in ("alpha", "beta"))
        return reg if ok and (epoch is None or reg["epoch"] != epoch) else None

    def run_task_in_thread(self, task, timeout=60):
        """run_task in a thread of its own: (the thread, a box that gets "r" the result or "e" the RatsError)."""
        box = {}

        def run():
            try:
                box["r"] = self.client.call("rats_core", "run_task", {"task": task}, timeout=timeout)
            except RatsError as e:
                box["e"] = e
        t = threading.Thread(target=run, daemon=True)
        t.start()
        return t, box

    def setUp(self):
        self.assertTrue(wait_for(self.both_registered, 20.0), "alpha and beta not registered within 20 s")

    # ---- tests (unittest runs them in name order) -----------------------------------------
    def test_01_register(self):
        reg = self.both_registered()
        self.assertIn("add", reg["members"]["alpha"]["actions"])
        self.assertEqual(reg["members"]["alpha"]["actions"]["add"]["schema"]["required"], ["a", "b"])

    def test_02_duplicate_id_refused_and_original_survives(self):
        p = start(["rosrun", "rats", "toy_member", "__name:=alpha"], os.path.join(self.tmp, "dup.log"))
        try:
            rc = p.wait(20)
        except subprocess.TimeoutExpired:
            self.fail("duplicate member did not exit within 20 s")
        self.assertNotEqual(rc, 0)
        with open(os.path.join(self.tmp, "dup.log")) as f:
            self.assertIn("already taken", f.read())
        self.assertEqual(self.client.call("alpha", "add", {"a": 1, "b": 1}, timeout=5), {"sum": 2})

    def test_03_stock_simple_action_client_hand_written_json(self):
        c = actionlib.SimpleActionClient("/alpha/rats", RatsAction)
        self.assertTrue(c.wait_for_server(rospy.Duration(10)))

        def send(text):
            c.send_goal(RatsGoal(json=text))
            self.assertTrue(c.wait_for_result(rospy.Duration(10)), "no result within 10 s")
            return c.get_state(), json.loads(c.get_result().json)

        state, res = send('{"header": {"protocol": 1, "agent_id": "alpha", "action_id": "add", "goal_id": "h1"},'
                          ' "params": {"a": 2, "b": 40}}')
        self.assertEqual(state, GoalStatus.SUCCEEDED)
        self.assertEqual(res["header"]["error_code"], 0)
        self.assertEqual(res["header"]["goal_id"], "h1")
        self.assertEqual(res["params"], {"sum": 42})
        state, res = send('{"header": {"protocol": 1, "agent_id": "alpha", "action_id": "add"')
        self.assertEqual((state, res["header"]["error_code"]), (GoalStatus.ABORTED, ErrorCode.INVALID_JSON))
        state, res = send('{"header": {"protocol": 1, "agent_id": "alpha", "action_id": "fly"}, "params": {}}')
        self.assertEqual((state, res["header"]["error_code"]), (GoalStatus.ABORTED, ErrorCode.UNKNOWN_ACTION))
        state, res = send('{"header": {"protocol": 2}, "params": []}')
        self.assertEqual((state, res["header"]["error_code"]), (GoalStatus.ABORTED, ErrorCode.SCHEMA))
        state, res = send("[" * 40 + "]" * 40)
        self.assertEqual(res["header"]["error_code"], ErrorCode.INVALID_JSON)
        state, res = send('{"header": {"protocol": 1, "agent_id": "alpha", "action_id": "echo"}, "params": {"x": "%s"}}'
                          % ("y" * 70000))
        self.assertEqual(res["header"]["error_code"], ErrorCode.INVALID_JSON)
        state, res = send('{"header": {"protocol": 1, "agent_id": "alpha", "action_id": "echo"}, "params": {"ok": 1}}')
        self.assertEqual((state, res["params"]), (GoalStatus.SUCCEEDED, {"ok": 1}))   # still alive

    def test_04_parallel_goals_and_feedback(self):
        out = {}
        fb = []

        def one(m):
            out[m] = self.client.call(m, "sleep", {"seconds": 2.0}, timeout=15, feedback_cb=fb.append)

        t0 = time.monotonic()
        ts = [threading.Thread(target=one, args=(m,)) for m in ("alpha", "alpha", "beta")]
        for t in ts:
            t.start()
        for t in ts:
            t.join(20)
        # 2 s each: alpha running its two goals one after the other would take >= 4 s
        self.assertLess(time.monotonic() - t0, 3.5, "goals did not run concurrently")
        self.assertEqual(set(out), {"alpha", "beta"})
        self.assertTrue(fb and "progress" in fb[0]["params"])

    def test_05_task_file_contract_net_and_memory(self):
        here = os.path.dirname(os.path.abspath(__file__))
        with open(os.path.join(here, "..", "..", "tasks", "example.yaml")) as f:
            text = f.read()
        res = self.client.call("rats_core", "run_task", {"task": text}, timeout=60)
        self.assertEqual(res["results"]["sum"], {"sum": 3})
        self.assertEqual(res["awards"][0]["winner"], "beta")        # cost_scale 0.5 bids lower
        self.assertEqual(res["recovered"][0]["error_code"], ErrorCode.PRECONDITION)
        get = rospy.ServiceProxy("/rats_core/memory/get", MemoryGet)
        self.assertEqual(json.loads(get(path="demo/sum").json), 3)
        with self.assertRaises(RatsError) as e:
            self.client.call("rats_core", "run_task", {"task": "steps:\n  - {agent: alpha, action: add}\n"
                                                                "  - {agent: alpha, actoin: add}\n"}, timeout=10)
        self.assertEqual(e.exception.code, ErrorCode.SCHEMA)
        self.assertIn("steps[1]", e.exception.message)

    def test_06_core_killed_and_restarted_members_back_memory_intact(self):
        rospy.wait_for_service("/rats_core/memory/set", 10)
        rospy.ServiceProxy("/rats_core/memory/set", MemorySet)(path="objects/eraser/size", json="[0.06, 0.018, 0.012]")
        epoch = self.registry()["epoch"]
        stop_group(self.core, 10.0, signal.SIGKILL)
        time.sleep(0.5)
        self.start_core()
        reg = wait_for(lambda: self.both_registered(epoch), 20.0)
        self.assertIsNotNone(reg, "members not re-registered with the new core")
        self.assertNotEqual(reg["epoch"], epoch)
        get = rospy.ServiceProxy("/rats_core/memory/get", MemoryGet)
        self.assertEqual(json.loads(get(path="objects/eraser/size").json), [0.06, 0.018, 0.012])

    def test_07_members_back_within_5s_of_core_start(self):
        epoch = self.registry()["epoch"]
        stop_group(self.core, 10.0, signal.SIGINT)
        self.start_core()
        # as soon as the new core answers at all, both members must be registered within 5 s
        first = wait_for(lambda: self.client.call("rats_core", "members", {}, timeout=2.0), 20.0)
        self.assertIsNotNone(first, "new core did not answer within 20 s")
        t_up = time.monotonic()
        reg = wait_for(lambda: self.both_registered(epoch), 5.0)
        self.assertIsNotNone(reg, "members not back within 5 s of the core answering")
        print("members back %.2f s after the new core answered" % (time.monotonic() - t_up), file=sys.stderr)

    def test_08_member_lost_aborts_task_and_others_go_safe(self):
        gamma = start(["rosrun", "rats", "toy_member", "__name:=gamma", "_inactivity_timeout:=0"],
                      os.path.join(self.tmp, "gamma.log"))
        self.assertTrue(wait_for(lambda: "gamma" in self.registry()["members"], 20.0), "gamma did not register")
        before = self.client.call("alpha", "count", {}, timeout=5)["safe_calls"]
        task = ("steps:\n  - {agent: alpha, action: echo}\n  - {agent: gamma, action: sleep, params: {seconds: 60}}\n"
                "  - {agent: alpha, action: echo}\n")
        t, box = self.run_task_in_thread(task)
        self.assertTrue(wait_for(lambda: self.client.call("rats_core", "members", {}, timeout=2)["members"]["gamma"]["busy"], 10.0))
        t_kill = time.monotonic()
        stop_group(gamma, 10.0, signal.SIGKILL)
        t.join(30)
        self.assertFalse(t.is_alive(), "task not aborted within 30 s of the member's death")
        self.assertEqual(box["e"].code, ErrorCode.MEMBER_LOST)
        self.assertIn("gamma", box["e"].message)
        self.assertLess(time.monotonic() - t_kill, 12.0)
        after = self.client.call("alpha", "count", {}, timeout=5)["safe_calls"]
        self.assertGreater(after, before, "alpha was not told to go safe")

    def test_09_unregister_while_idle_leaves_planning(self):
        delta = start(["rosrun", "rats", "toy_member", "__name:=delta"], os.path.join(self.tmp, "delta.log"))
        self.assertTrue(wait_for(lambda: "delta" in self.registry()["members"], 20.0))
        stop_group(delta, 10.0, signal.SIGINT)          # clean shutdown → unregister
        self.assertTrue(wait_for(lambda: "delta" not in self.registry()["members"], 10.0))
        with self.assertRaises(RatsError) as e:
            self.client.call("rats_core", "check_task", {"task": "steps: [{agent: delta, action: echo}]"}, timeout=5)
        self.assertEqual(e.exception.code, ErrorCode.UNKNOWN_ACTION)

    def test_10_safe_state_after_action_when_core_gone(self):
        before = self.client.call("beta", "count", {}, timeout=5)["safe_calls"]
        box = {}
        t = threading.Thread(target=lambda: box.update(r=self.client.call("beta", "sleep", {"seconds": 2.0}, timeout=20)))
        t.start()
        time.sleep(0.5)
        stop_group(self.core, 10.0, signal.SIGINT)
        t.join(20)
        self.assertEqual(box["r"]["slept"], 2.0)      # the running action finished
        self.assertTrue(wait_for(lambda: self.client.call("beta", "count", {}, timeout=5)["safe_calls"] > before, 5.0),
                        "beta did not go safe after finishing with the core gone")
        # memory calls fail clearly without a core
        res = self.client.call_envelope("alpha", "add", {"a": 1, "b": 2, "store": "x"}, timeout=10)
        self.assertEqual(res["header"]["error_code"], ErrorCode.MEMBER_LOST)
        self.assertIn("core", res["header"]["error_message"])
        self.start_core()

    def test_11_console(self):
        env = dict(os.environ)
        r = subprocess.run(["rats", "members"], capture_output=True, text=True, timeout=30, env=env)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("alpha", r.stdout)
        r = subprocess.run(["rats", "call", "alpha", "add", "--params", '{"a": 1, "b": 5}', "-q"],
                           capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(json.loads(r.stdout), {"sum": 6})
        r = subprocess.run(["rats", "call", "alpha", "nope"], capture_output=True, text=True, timeout=30)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("UNKNOWN_ACTION", r.stderr)
        r = subprocess.run(["rats", "memory", "set", "demo/x", '{"v": 1}'], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 0, r.stderr)
        r = subprocess.run(["rats", "memory", "get", "demo/x"], capture_output=True, text=True, timeout=30)
        self.assertEqual(json.loads(r.stdout), {"v": 1})
        r = subprocess.run(["rats", "memory", "get", "demo/none"], capture_output=True, text=True, timeout=30)
        self.assertEqual(r.returncode, 1)
        self.assertIn("MISSING_PARAM", r.stderr)


    def test_12_memory_changes_announced(self):
        from rats_msgs.msg import MemoryChange
        got = []
        sub = rospy.Subscriber("/rats_core/memory/changes", MemoryChange, got.append)
        try:
            self.assertTrue(wait_for(lambda: sub.get_num_connections() > 0, 10.0))
            rospy.ServiceProxy("/rats_core/memory/set", MemorySet)(path="objects/box/size", json="[1, 2, 3]")
            self.assertTrue(wait_for(lambda: any(m.path == "objects/box/size" for m in got), 5.0))
            m = [m for m in got if m.path == "objects/box/size"][0]
            self.assertEqual((m.op, json.loads(m.json)), ("set", [1, 2, 3]))
            with open(self.memory_file) as f:          # acknowledged = on disk
                self.assertEqual(json.load(f)["objects"]["box"]["size"], [1, 2, 3])
        finally:
            sub.unregister()

    def test_13_watch_shows_progress(self):
        w = subprocess.Popen(["rats", "watch", "--duration", "8"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, start_new_session=True)
        PROCS.append(w)
        # the console needs a moment to start and subscribe (longer under load): run the task again
        # and again until the watch ends, instead of guessing how long that moment is
        deadline = time.monotonic() + 30.0
        while w.poll() is None and time.monotonic() < deadline:
            self.client.call("rats_core", "run_task", {"task": "task: watched\nsteps: [{agent: alpha, action: echo}]"},
                             timeout=20)
            time.sleep(0.5)
        out, _ = w.communicate(timeout=30)
        self.assertEqual(w.returncode, 0, out)
        self.assertIn("task_start", out)
        self.assertIn("watched", out)
        self.assertIn("step_end", out)


    def test_14_killed_member_restarts_under_its_id_at_once(self):
        log = os.path.join(self.tmp, "eps-%d.log")
        eps = start(["rosrun", "rats", "toy_member", "__name:=epsilon"], log % 1)
        self.assertTrue(wait_for(lambda: "epsilon" in self.registry()["members"], 20.0))
        stop_group(eps, 10.0, signal.SIGKILL)     # no unregister: master and core still list it
        again = start(["rosrun", "rats", "toy_member", "__name:=epsilon"], log % 2)
        self.assertTrue(wait_for(lambda: self.client.call("epsilon", "add", {"a": 2, "b": 2}, timeout=2) == {"sum": 4},
                                 20.0), "a killed member could not come back under its id")
        self.assertIsNone(again.poll())
        stop_group(again, 10.0)


    def test_15_inactivity_safe_state_but_never_during_a_task(self):
        zeta = start(["rosrun", "rats", "toy_member", "__name:=zeta", "_inactivity_timeout:=1.0"],
                     os.path.join(self.tmp, "zeta.log"))
        try:
            self.assertTrue(wait_for(lambda: "zeta" in self.registry()["members"], 20.0))
            self.client.call("zeta", "sleep", {"seconds": 0.1}, timeout=10)
            # each count goal is activity itself: poll slower than the 1 s timeout (+1 s check period)
            self.assertTrue(wait_for(lambda: self.client.call("zeta", "count", {}, timeout=5)["safe_calls"] >= 1, 10.0,
                                     period=2.5), "no safe_state after 1 s of inactivity")
            time.sleep(2.5)     # let the inactivity after the count goal pass too
            before = self.client.call("zeta", "count", {}, timeout=5)["safe_calls"]
            task = ("steps:\n  - {agent: zeta, action: sleep, params: {seconds: 0.1}}\n"
                    "  - {agent: alpha, action: sleep, params: {seconds: 3.5}}\n  - {agent: zeta, action: echo}\n")
            self.client.call("rats_core", "run_task", {"task": task}, timeout=30)
            # zeta idled 3.5 s inside the task: no inactivity safe_state then
            self.assertEqual(self.client.call("zeta", "count", {}, timeout=5)["safe_calls"], before)
        finally:
            stop_group(zeta, 10.0)


    def test_16_repeated_core_restarts(self):
        rospy.ServiceProxy("/rats_core/memory/set", MemorySet)(path="restarts/marker", json='"kept"')
        worst = 0.0
        for i in range(3):
            epoch = self.registry()["epoch"]
            stop_group(self.core, 10.0, signal.SIGKILL if i % 2 else signal.SIGINT)
            self.start_core()
            self.assertIsNotNone(wait_for(lambda: self.client.call("rats_core", "members", {}, timeout=2.0), 20.0))
            t_up = time.monotonic()
            self.assertIsNotNone(wait_for(lambda: self.both_registered(epoch), 5.0), "restart %d: members not back" % i)
            worst = max(worst, time.monotonic() - t_up)
            get = rospy.ServiceProxy("/rats_core/memory/get", MemoryGet)
            self.assertEqual(json.loads(get(path="restarts/marker").json), "kept")
        print("3 core restarts: members back at most %.2f s after the core answered" % worst, file=sys.stderr)

    def test_17_lost_result_resent_goal_runs_once(self):
        """At most once (issue 12 item 3): a goal sent by a client that never hears the result (no
        result subscription: the link 'dropped'), re-sent with the same id after actionlib forgot
        it, is answered with the stored result; the action ran once."""
        from actionlib_msgs.msg import GoalID, GoalStatusArray
        from rats_msgs.msg import RatsActionGoal
        from rats.protocol import encode
        from rats_msgs.envelope import make_envelope
        sleeps0 = self.client.call("alpha", "count", {}, timeout=5.0)["sleeps"]
        gid = "test-lost-result-%d" % os.getpid()
        text = encode(make_envelope("alpha", "sleep", {"seconds": 0.2}, goal_id=gid))
        statuses = []
        status_sub = rospy.Subscriber("/alpha/rats/status", GoalStatusArray,
                                      lambda m: statuses.append({s.goal_id.id: s.status for s in m.status_list}))
        pub = rospy.Publisher("/alpha/rats/goal", RatsActionGoal, queue_size=10)
        try:
            self.assertTrue(wait_for(lambda: pub.get_num_connections() > 0, 10.0), "no goal link to alpha")
            msg = RatsActionGoal()
            msg.goal_id = GoalID(stamp=rospy.Time.now(), id=gid)
            msg.goal.json = text
            pub.publish(msg)
            # the goal ran (the counter moved) ...
            self.assertTrue(wait_for(lambda: self.client.call("alpha", "count", {}, timeout=5.0)["sleeps"] > sleeps0, 15.0),
                            "the goal never ran")
            # ... and actionlib has forgotten it (gone from the status list after status_list_timeout)
            seen = wait_for(lambda: any(gid in st for st in statuses) and gid not in statuses[-1], 15.0)
            self.assertTrue(seen, "the goal did not leave /alpha/rats/status")
        finally:
            status_sub.unregister()
            pub.unregister()
        status, result = self.client.send_text("alpha", text, timeout=10.0, goal_id=gid)
        self.assertEqual(status, GoalStatus.SUCCEEDED)
        self.assertEqual(json.loads(result)["params"]["slept"], 0.2)
        self.assertEqual(self.client.call("alpha", "count", {}, timeout=5.0)["sleeps"], sleeps0 + 1,
                         "the re-sent goal ran a second time")

    def test_18_idle_member_safe_within_10s_of_losing_the_core(self):
        """Issue 12 item 2: an idle member (no inactivity timer here: inactivity_timeout 0) whose
        core is killed reaches its safe state within 10 s (wall)."""
        self.client.call("beta", "sleep", {"seconds": 0.1}, timeout=10)   # activity: not safe any more
        before = self.client.call("beta", "count", {}, timeout=5)["safe_calls"]
        time.sleep(0.2)
        t0 = time.monotonic()
        stop_group(self.core, 10.0, signal.SIGKILL)
        try:
            went = wait_for(lambda: self.client.call("beta", "count", {}, timeout=5)["safe_calls"] > before, 10.0)
            dt = time.monotonic() - t0
            self.assertTrue(went, "beta did not go safe within 10 s of the core's death")
            print("idle member safe %.1f s after the core was killed" % dt, file=sys.stderr)
        finally:
            self.start_core()

    def test_19_core_restarted_at_once_run_task_caller_told(self):
        """Issue 12 (found by CI): rats_core SIGKILLed and restarted at once, while a task runs.
        The new core is back in < 1 s, before the caller's "link down for 1 s" rule looked, so
        the caller must tell the restart from the result link's new process: MEMBER_LOST soon,
        not a wait for a result no process will send."""
        task = "steps:\n  - {agent: alpha, action: sleep, params: {seconds: 30}}\n"
        t, box = self.run_task_in_thread(task)
        self.assertTrue(wait_for(lambda: self.registry()["members"]["alpha"]["busy"], 10.0), "the task did not start")
        stop_group(self.core, 10.0, signal.SIGKILL)
        t_kill = time.monotonic()
        self.start_core()
        t.join(20.0)
        self.assertFalse(t.is_alive(), "run_task's caller got no answer 20 s after the core's restart")
        self.assertIn("e", box, "run_task returned a result from a killed core: %s" % box.get("r"))
        self.assertEqual(box["e"].code, ErrorCode.MEMBER_LOST, box["e"].message)
        self.assertIn("rats_core", box["e"].message)
        print("run_task's caller told %.1f s after the core's kill and restart: %s"
              % (time.monotonic() - t_kill, box["e"].message), file=sys.stderr)


if __name__ == "__main__":
    rostest.rosrun("rats", "test_framework", Framework, sys.argv)
