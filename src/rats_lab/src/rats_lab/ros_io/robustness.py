"""The robustness protocol's ROS side (issue 12 item 1): a lab of its own, the kills, the restarts,
and what ground truth says about the robots. The rules and the tally are :mod:`rats_lab.robustness`.

    lab = RobustnessLab(seed=1)         # roslaunch rats_lab lab.launch on a free port, its own ROS_HOME
    lab.start()                         # the master, lab_sim, rats_core, every member; rospy node here
    rec = lab.repetition(plan(...), task_text)
    lab.close()

A repetition: the scene is set up (lab_sim reset: object back on the floor, robots home; grippers
opened through RATS; the object's data into the memory), the task starts through ``rats_core``,
the plan's victim is SIGKILLed at its trigger and restarted at once with its own command line
(what roslaunch's respawn does; the node's private parameters are still on the parameter
server) — the restart is the first intervention. The harness records the task's end (code,
message, when), the robots' safe state from ground truth (joint states, the object's and Rose's
true poses) against :func:`rats_lab.robustness.safe_due`, whether every node still answers, and
the re-trigger after a scene reset — the second intervention. Ground truth is read here for the
verdicts only; no RATS node reads it.

Every wait is bounded (wall time); every process started here is ended by ``close()``.
"""
import json
import os
import shutil
import signal
import subprocess
import tempfile
import threading
import time
import xmlrpc.client

import numpy as np
from rats_msgs.error_codes import ErrorCode
from ros_helpers.processes import free_port, stop_group

from lab_sim.world import load_config

from rats_lab import robustness as R
from rats_lab import scenario

ARMS = ("rose", "dummy")
ARM_JOINTS = ["arm_joint_%d" % i for i in range(1, 6)]
FINGERS = ["gripper_finger_joint_l", "gripper_finger_joint_r"]
STABLE_S = 1.0        # s wall a robot must stay safe to count as safe
MONITOR_CAP_S = 60.0  # s wall after the kill at most spent watching the robots
NODE_GONE_S = 10.0    # s wall for a SIGKILLed process to vanish
RESTART_S = 120.0     # s wall for a restarted node to be up (a loaded 2-core machine: 20-30 s seen)


def _pid_gone(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split(")")[-1].split()[0] in ("Z", "X")   # a zombie is dead (its parent reaps it)
    except OSError:
        return True


class Watch:
    """Heartbeats, core progress, joint states and ground truth, each with its wall-clock time."""

    def __init__(self):
        import rospy
        from geometry_msgs.msg import PoseStamped
        from rats_msgs.msg import Heartbeat
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        self.lock = threading.Lock()
        self.hb = {}          # member -> [(t, state)]
        self.events = []      # (t, progress event dict)
        self.q = {}           # robot -> (t, q[5], fingers[2])
        self.truth = {}       # name -> [(t, xyz, quat)]
        self.subs = [rospy.Subscriber("/rats/heartbeat", Heartbeat, self._hb, queue_size=200),
                     rospy.Subscriber("/rats_core/progress", String, self._progress, queue_size=200)]
        for r in ARMS:
            self.subs.append(rospy.Subscriber("/%s/arm_1/joint_states" % r, JointState, self._js, callback_args=r,
                                              queue_size=5))
        for k in ("object", "rose"):
            self.subs.append(rospy.Subscriber("/lab_sim/ground_truth/" + k, PoseStamped, self._gt, callback_args=k,
                                              queue_size=5))

    def _hb(self, msg):
        with self.lock:
            self.hb.setdefault(msg.member_id, []).append((time.monotonic(), msg.state))
            del self.hb[msg.member_id][:-400]

    def _progress(self, msg):
        try:
            e = json.loads(msg.data)
        except ValueError:
            return
        with self.lock:
            self.events.append((time.monotonic(), e))

    def _js(self, msg, robot):
        d = dict(zip(msg.name, msg.position))
        if all(j in d for j in ARM_JOINTS + FINGERS):
            with self.lock:
                self.q[robot] = (time.monotonic(), [d[j] for j in ARM_JOINTS], [d[f] for f in FINGERS])

    def _gt(self, msg, key):
        p, o = msg.pose.position, msg.pose.orientation
        with self.lock:
            h = self.truth.setdefault(key, [])
            h.append((time.monotonic(), (p.x, p.y, p.z), (o.x, o.y, o.z, o.w)))
            del h[:-200]

    # -- queries --------------------------------------------------------------------------------
    def heartbeat_after(self, member, t, state_not=None):
        """Wall time of the first heartbeat of ``member`` after ``t`` (whose state is not ``state_not``)."""
        with self.lock:
            for ts, st in self.hb.get(member, []):
                if ts > t and (state_not is None or st != state_not):
                    return ts
        return None

    def last_state(self, member):
        with self.lock:
            h = self.hb.get(member)
            return (h[-1][0], h[-1][1]) if h else (None, None)

    def event(self, pred, after):
        with self.lock:
            for ts, e in self.events:
                if ts > after and pred(e):
                    return ts, e
        return None

    def base_speed(self, window=0.5):
        with self.lock:
            h = list(self.truth.get("rose", []))
        if len(h) < 2:
            return None
        t1, p1, _ = h[-1]
        old = [x for x in h if x[0] <= t1 - window] or h[:1]
        t0, p0, _ = old[-1]
        return R.planar_speed(p0, p1, t1 - t0)

    def _last(self, name):
        """The newest (t, position, quaternion) of ``name``'s true pose, or None."""
        with self.lock:
            h = self.truth.get(name)
            return h[-1] if h else None

    def rose_arm_base(self):
        import math
        from youbot_lab_description import urdf
        from ros_helpers.transforms import yaw_of_quat
        last = self._last("rose")
        if last is None:
            return None
        _, p, q = last
        yaw = yaw_of_quat(q)
        T = np.eye(4)
        T[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        T[:3, 3] = (p[0] + math.cos(yaw) * urdf.ARM_MOUNT_X, p[1] + math.sin(yaw) * urdf.ARM_MOUNT_X, urdf.PLATE_TOP)
        return T

    def object_xyz(self):
        with self.lock:
            h = self.truth.get("object")
            return np.array(h[-1][1]) if h else None

    def object_xy(self):
        p = self.object_xyz()
        return None if p is None else (float(p[0]), float(p[1]))

    def object_pose(self):
        """(x, y, z, yaw) of the object's true pose in map (the scenario report's final error)."""
        from ros_helpers.transforms import yaw_of_quat
        last = self._last("object")
        if last is None:
            return None
        _, p, q = last
        return (p[0], p[1], p[2], yaw_of_quat(q))

    def close(self):
        for s in self.subs:
            s.unregister()


class RobustnessLab:
    """One lab (roslaunch rats_lab lab.launch) and the harness' rospy node."""

    def __init__(self, seed=1, launch_args=(), log=print, members=("hawk", "eye", "rose", "dummy", "signal_light"),
                 real_time_factor=1.0):
        """``real_time_factor``: lab_sim's (sim s per wall s; it slows down when the machine cannot keep
        it, never skips physics). Motions and the blink run on sim time; heartbeats, member loss
        and the safety deadlines checked here on wall time. Noticing a loss takes as long at any
        factor, a safe-state motion 1/X of its wall time at X: each robot's ``kill_to_safe_sim_s``
        (watch_safety) shows the whole way to safety as it would take at 1x."""
        self.seed = int(seed)
        self.launch_args = ["real_time_factor:=%g" % float(real_time_factor)] + list(launch_args)
        self.log = log
        self.members = tuple(members)
        self.work = tempfile.mkdtemp(prefix="rats_robustness_")
        self.port = free_port()
        self.env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % self.port,
                        ROS_HOME=os.path.join(self.work, "ros_home"), ROS_IP="127.0.0.1", ROS_HOSTNAME="127.0.0.1")
        self.procs = []      # the roslaunch and every node restarted here
        self.watch = None
        self.client = None

    # -- processes ------------------------------------------------------------------------------
    def start(self, timeout=180.0):
        """Launch the lab; make this process a ROS node of it; wait until every member is registered."""
        log = open(os.path.join(self.work, "roslaunch.log"), "w")
        self.procs.append(subprocess.Popen(
            ["roslaunch", "-p", str(self.port), "rats_lab", "lab.launch", "seed:=%d" % self.seed,
             "memory_file:=%s" % os.path.join(self.work, "memory.json")] + self.launch_args,
            env=self.env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, start_new_session=True))
        # rospy reads the master's address from the environment when the node starts
        for k in ("ROS_MASTER_URI", "ROS_HOME", "ROS_IP", "ROS_HOSTNAME"):
            os.environ[k] = self.env[k]
        import rospy
        deadline = time.monotonic() + timeout
        import rosgraph
        while not rosgraph.Master("/robustness").is_online():
            if time.monotonic() > deadline or self.procs[0].poll() is not None:
                raise RuntimeError("the lab's master did not come up (log %s)" % log.name)
            time.sleep(0.3)
        rospy.init_node("robustness", disable_signals=True)
        from rats.ros_io.client import RatsClient
        from rats.ros_io.memory_client import CoreMemory
        self.client = RatsClient(connect_timeout=30.0)
        self.memory = CoreMemory(timeout=10.0)
        self.watch = Watch()
        if not self.wait(lambda: self.registered(alive=True) >= set(self.members), deadline - time.monotonic()):
            raise RuntimeError("members not registered within %.0f s: have %s" % (timeout, sorted(self.registered())))

    def close(self):
        if self.watch is not None:
            self.watch.close()
        for p in reversed(self.procs):
            stop_group(p)
        shutil.rmtree(self.work, ignore_errors=True)

    def node_pid(self, node):
        import rosgraph
        try:
            uri = rosgraph.Master("/robustness").lookupNode("/" + node)
            code, _, pid = xmlrpc.client.ServerProxy(uri).getPid("/robustness")
            return int(pid) if code == 1 else None
        except Exception:   # noqa: BLE001 - not there / not answering
            return None

    def kill(self, node):
        """SIGKILL ``node``'s process; returns (its command line, kill time, pid) once it is gone."""
        pid = self.node_pid(node)
        if pid is None:
            raise RuntimeError("no running node /%s to kill" % node)
        with open("/proc/%d/cmdline" % pid, "rb") as f:
            cmd = [a.decode() for a in f.read().split(b"\0") if a]
        os.kill(pid, signal.SIGKILL)
        t_kill = time.monotonic()
        if not self.wait(lambda: _pid_gone(pid), NODE_GONE_S, 0.02):
            raise RuntimeError("/%s (pid %d) still there %.0f s after SIGKILL" % (node, pid, NODE_GONE_S))
        return cmd, t_kill, pid

    def restart(self, node, cmd):
        """Start the node again with its own command line (as roslaunch's respawn would)."""
        log = open(os.path.join(self.work, "restart_%s_%d.log" % (node, len(self.procs))), "w")
        self.procs.append(subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                           stdin=subprocess.DEVNULL, start_new_session=True,
                                           cwd=self.env["ROS_HOME"] if os.path.isdir(self.env["ROS_HOME"]) else None))

    # -- RATS -----------------------------------------------------------------------------------
    @staticmethod
    def wait(pred, timeout, period=0.2):
        deadline = time.monotonic() + max(0.0, timeout)
        while True:
            v = pred()
            if v or time.monotonic() > deadline:
                return v
            time.sleep(period)

    def registry(self):
        from rats.errors import RatsError
        try:
            return self.client.call("rats_core", "members", {}, timeout=5.0)["members"]
        except RatsError:
            return {}

    def registered(self, alive=False):
        return {m for m, v in self.registry().items() if v.get("alive") or not alive}

    def idle(self, members):
        reg = self.registry()
        return all(reg.get(m, {}).get("alive") and reg[m].get("state") in ("idle", "safe") and not reg[m].get("busy")
                   for m in members)

    def prepare_scene(self, timeout=90.0):
        """The operator's scene reset between runs: the object back on the floor and the robots home
        (lab_sim reset), both grippers opened through RATS (the members forget what they held)."""
        import rospy
        from lab_sim.srv import Reset
        deadline = time.monotonic() + timeout
        if not self.wait(lambda: self.idle(self.members), timeout):
            raise RuntimeError("members not idle before the scene reset: %s" % json.dumps(self.registry())[:800])
        rospy.wait_for_service("/lab_sim/reset", timeout=30.0)
        ok = rospy.ServiceProxy("/lab_sim/reset", Reset)(self.seed)
        if not ok.success:
            raise RuntimeError("lab_sim reset failed: %s" % ok.message)
        # both grippers at once (one blink of the light for the two; each call bounded)
        errors = []

        def open_gripper(arm):
            try:
                self.client.call(arm, "gripper_open", {}, timeout=60.0)
            except Exception as e:   # noqa: BLE001 - RatsError; reported below
                errors.append("%s: %s" % (arm, getattr(e, "message", e)))
        threads = [threading.Thread(target=open_gripper, args=(arm,), daemon=True) for arm in ARMS]
        for t in threads:
            t.start()
        for t in threads:
            t.join(70.0)
        if errors or any(t.is_alive() for t in threads):
            raise RuntimeError("opening the grippers failed: %s" % ("; ".join(errors) or "no answer within 70 s"))
        if not self.wait(lambda: self.idle(self.members), deadline - time.monotonic()):
            raise RuntimeError("members not idle after the scene reset")

    def start_task(self, timeout, variant=None):
        """The tidy-up as the operator triggers it (rats_lab.scenario.run: the object's data into the
        memory, then tasks/tidy_up.yaml through rats_core), in a thread; returns its box. ``variant``:
        the handover's (written to memory ``scenario/variant``; None: what the memory or the task
        file says)."""
        box = {"done": threading.Event()}

        def run():
            t0 = time.monotonic()
            try:
                # ground truth for the report's final error (the object on the table at its target,
                # as tidy_up.test asserts); no RATS node reads it
                rep = scenario.run(load_config(), self.client, self.memory, members=self.members, timeout=timeout,
                                   log=lambda *a: None, variant=variant, ground_truth=self.watch.object_xy,
                                   object_truth=self.watch.object_pose)
                m = rep.get("metrics") or {}
                box["metrics"] = {k: m.get(k) for k in ("result", "variant", "k", "j", "iota_m", "final_error_m",
                                                        "t_s", "t_sim_s")}
                box["code"] = int(m.get("error_code") or 0) if rep.get("ok") or m.get("error_code") else -1
                box["message"] = m.get("error_message") or ("" if rep.get("ok") else "report not ok: %s" % [
                    r for r in rep.get("steps", []) if r.get("ok") is False][:2])
            except Exception as e:   # noqa: BLE001 - RatsError carries the code
                box["code"] = int(getattr(e, "code", -1))
                box["message"] = getattr(e, "message", str(e))
            box["t_end"] = time.monotonic()
            box["seconds"] = round(box["t_end"] - t0, 1)
            box["done"].set()
        threading.Thread(target=run, daemon=True, name="robustness-task").start()
        return box

    # -- one repetition --------------------------------------------------------------------------
    def repetition(self, plan, task_timeout=480.0, retriggers=0, variant=None, retrigger_variant=None):
        """Run one repetition of ``plan`` (rats_lab.robustness.plan); returns its record.
        ``retriggers``: how often at most the task is triggered once more while it fails
        HANDOVER_FAILED (a class-3 failure of the tidy-up itself, not the kill's); each one is
        an intervention. 0 (the default since the receiver miss of issue 10 is fixed): one
        re-trigger, and a failed one fails the repetition. ``variant`` / ``retrigger_variant``: the
        handover variant of the task that is killed / of the re-trigger (None: the memory's or the
        task file's, give)."""
        rec = {"scenario": plan["scenario"], "plan": plan, "interventions": []}
        self.prepare_scene()
        t_start = time.monotonic()
        box = self.start_task(task_timeout, variant)
        victim = plan["victim"]
        if plan["trigger"] == "delay":
            if box["done"].wait(plan["delay"]):
                rec["error"] = "the task ended (%s) before the kill at %.1f s" % (box.get("code"), plan["delay"])
                return rec
            if self.watch.event(lambda e: e.get("event") == "step_start" and e.get("action") == "handover_prepare",
                                t_start):
                rec["note"] = "the handover had started when the kill came"
        else:
            def reached():
                first = self.watch.event(lambda e: e.get("event") == "step_start" and e.get("action") == "arm_base",
                                         t_start)     # the handover's negotiation begins with arm_base
                return first is not None and self.watch.event(
                    lambda e: e.get("event") == "step_start" and e.get("agent") == victim
                    and e.get("action") == plan["step"], first[0] - 1e-6)
            hit = self.wait(lambda: box["done"].is_set() or reached(), task_timeout, 0.02)
            if box["done"].is_set() or not hit:
                rec["error"] = "the handover step %s/%s never started (task: %s %s)" % (
                    victim, plan["step"], box.get("code"), box.get("message", "")[:300])
                return rec
            time.sleep(plan["delay"])
        cmd, t_kill, old_pid = self.kill(victim)
        sim_kill = self.sim_now()
        rec["killed_at_s"] = round(t_kill - t_start, 2)
        busy = {m: self.watch.last_state(m)[1] for m in self.members}
        rec["states_at_kill"] = busy
        self.restart(victim, cmd)
        rec["interventions"].append({"what": "restart", "node": victim})
        safety = {}
        watcher = threading.Thread(target=lambda: safety.update(self.watch_safety(plan["scenario"], victim, t_kill,
                                                                                              sim_kill)),
                                   daemon=True, name="robustness-safety")
        watcher.start()
        # the task's end
        if box["done"].wait(90.0):
            rec["abort_code"], rec["abort_message"] = box["code"], box["message"]
            rec["abort_after_s"] = round(box["t_end"] - t_kill, 2)
        else:
            rec["abort_code"], rec["abort_message"] = None, "no result 90 s after the kill"
            rec["hung"] = "rats_core's run_task"
        watcher.join(MONITOR_CAP_S + 5.0)
        rec["safe"] = safety
        t_up = self.wait(lambda: (self.node_pid(victim) not in (None, old_pid)) and time.monotonic(), RESTART_S)
        rec["restart_s"] = round(t_up - t_kill, 1) if t_up else None
        hung = self.hung_nodes() if t_up else "/%s did not come back within %.0f s of its restart" % (victim, RESTART_S)
        if hung:
            rec["hung"] = ", ".join(filter(None, [rec.get("hung"), hung]))
        # the re-trigger (after the operator's scene reset); with ``retriggers`` > 0 a tidy-up
        # that fails in its own class-3 way (HANDOVER_FAILED) is re-triggered again, each counted
        for attempt in range(1 + max(0, retriggers)):
            rec["interventions"].append({"what": "re-trigger"})
            try:
                self.prepare_scene()
            except RuntimeError as e:
                rec["retrigger_code"], rec["retrigger_message"] = None, "scene reset failed: %s" % e
                return rec
            again = self.start_task(task_timeout, retrigger_variant)
            again["done"].wait(task_timeout + 30.0)
            rec["retrigger_code"] = again.get("code")
            rec["retrigger_message"] = again.get("message", "no result")
            rec["retrigger_s"] = again.get("seconds")
            rec["retrigger_metrics"] = again.get("metrics")
            rec.setdefault("retriggers", []).append({"code": rec["retrigger_code"], "s": rec["retrigger_s"],
                                                     "message": (rec["retrigger_message"] or "")[:200]})
            if rec["retrigger_code"] != int(ErrorCode.HANDOVER_FAILED):
                break
        return rec

    def holding(self, robot, q):
        """Ground truth: the object within HOLD_DIST of ``robot``'s tool point and off the floor."""
        import rats_ik
        obj = self.watch.object_xyz()
        if obj is None or obj[2] < 0.05:
            return False
        if robot == "dummy":
            b = load_config()["robots"]["dummy"]["arm_base"]
            B = rats_ik.pose(*b["xyz"], 0.0, 0.0, b["yaw"])
        else:
            B = self.watch.rose_arm_base()
            if B is None:
                return False
        tool = (B @ rats_ik.fk(q))[:3, 3]
        return float(np.linalg.norm(obj - tool)) < R.HOLD_DIST

    def robot_state(self, robot):
        import rats_ik
        with self.watch.lock:
            js = self.watch.q.get(robot)
        if js is None or time.monotonic() - js[0] > 2.0:
            return False, "joint states stale"
        speed = self.watch.base_speed() if robot == "rose" else None
        return R.robot_safe(js[1], rats_ik.FOLD, rats_ik.CANDLE, self.holding(robot, js[1]), speed)

    @staticmethod
    def sim_now():
        """lab_sim's clock (s; this node runs on /use_sim_time), None before the first /clock."""
        import rospy
        t = rospy.get_time()
        return t if t > 0 else None

    def watch_safety(self, scenario, victim, t_kill, sim_kill=None):
        """Per robot: when it was first safe (and stayed so STABLE_S) against its due time, and
        how long after the kill that was in wall and in sim seconds: the deadline is wall time,
        but a safe-state motion runs on sim time, so at a real_time_factor X it takes 1/X of its
        wall time; ``kill_to_safe_sim_s`` is what it would have taken at 1x, motions included."""
        out = {r: {"ok": False} for r in ARMS}
        since = {r: None for r in ARMS}
        sim_since = {r: None for r in ARMS}
        cap = t_kill + MONITOR_CAP_S
        while time.monotonic() < cap and not all(v.get("done") for v in out.values()):
            now = time.monotonic()
            for r in ARMS:
                v = out[r]
                if v.get("done"):
                    continue
                t_back = self.watch.heartbeat_after(victim, t_kill) if r == victim else None
                t_idle = self.watch.heartbeat_after(r, t_kill, state_not="busy") if scenario == "core" else None
                due = R.safe_due(scenario, r, victim, t_kill, t_back, t_idle)
                ok, why = self.robot_state(r)
                if ok:
                    if since[r] is None:
                        since[r], sim_since[r] = now, self.sim_now()
                    if now - since[r] >= STABLE_S:
                        ref = due - R.SAFE_S if due is not None else t_kill
                        v.update(ok=due is None or since[r] <= due, done=True, why=why,
                                 after_s=round(since[r] - ref, 2), ref="kill" if ref == t_kill else (
                                     "member back" if r == victim else "action finished"),
                                 kill_to_safe_s=round(max(0.0, since[r] - t_kill), 2),
                                 kill_to_safe_sim_s=None if sim_kill is None or sim_since[r] is None
                                 else round(max(0.0, sim_since[r] - sim_kill), 2))
                else:
                    since[r] = sim_since[r] = None
                    v["why"] = why
                    if due is not None and now > due + STABLE_S:
                        v.update(ok=False, done=True, after_s=None)
            time.sleep(0.05)
        return out

    def hung_nodes(self, timeout=60.0):
        """'' if every member is alive in the registry again and every lab node answers getPid."""
        import rosgraph
        alive = self.wait(lambda: self.registered(alive=True) >= set(self.members), timeout)
        bad = [] if alive else ["not registered/alive: %s" % sorted(set(self.members) - self.registered(alive=True))]
        try:
            nodes = rosgraph.Master("/robustness").getSystemState()
            names = sorted({n for kind in nodes for _, ns in kind for n in ns})
        except Exception as e:   # noqa: BLE001
            return "master unreachable: %s" % e
        for n in names:
            if n == "/robustness":
                continue
            if self.node_pid(n.lstrip("/")) is None:
                bad.append(n + " does not answer")
        return "; ".join(bad)
