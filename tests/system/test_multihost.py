"""System test (pytest, own masters): the lab on three hosts (issue 12 item 4, SPEC §10 "Several hosts").

Hosts are Linux network namespaces joined by veth pairs on 169.254.0.0/16 (a bridge in the lab
host's namespace is the switch):

    lab   169.254.10.1  master, rats_core, hawk          (rats_lab host_lab.launch sim:=false sim_time:=true)
    rose  169.254.10.2  rose, eye (+ base_guard)          (rats_lab host_rose.launch sim_time:=true rose_*:=)
    dummy 169.254.10.3  dummy (+ signal_light)            (rats_lab host_dummy.launch sim_time:=true)
    sim   169.254.10.4  lab_sim + robot_state_publishers  (rats_lab host_lab.launch core:=false hawk:=false
                                                           object_*:= rose_*:=)

The simulator stands for the robots' own hardware: on the real robots each youBot driver runs on
its robot's PC, so Rose's WLAN going down does not cut Rose from her driver. Here the simulator
has a namespace of its own with a second, direct link to Rose ("Rose's EtherCAT"): cutting Rose's
switch link (``ip link set … down`` in her namespace) cuts her from the master, the core and Dummy
but not from her (simulated) driver.

The test (the outer pytest process) builds the network, starts the hosts with ``ip netns exec``
(the simulator's and the robots' at once, as lab.launch starts its nodes), and runs its checks as
a ROS node inside the lab namespace (this file with ``--inside``), which prints one JSON line per check:
  1. every member registers with the core across the hosts, and the tidy-up (rats_lab's
     tasks/tidy_up.yaml through the scenario driver, as ``make demo``) succeeds: Hawk (lab host)
     finds the eraser, Rose (rose host) fetches it with Eye, the core negotiates and sequences the
     handover to Dummy (dummy host) and Dummy puts it away - ground truth: on the table within
     2 cm of its target, handover k 4. The eraser lies on the floor ~1.2 m in front of Dummy
     (inside Hawk's calibrated view) and Rose starts 0.2 m from her pickup spot for it, so that
     her drives are short (0.2 m to the eraser, ~0.4 m holding it; the demo's are ~0.4 m and
     ~1.5 m): the handover (negotiation included) and its messages are the full demo's;
  2. Rose's link is cut mid-task (as her arm swings away from candle): the core reports
     MEMBER_LOST for rose, both arms reach a safe state (folded: both grippers are empty) within
     10 s of the cut (joint states);
  3. with the link back Rose re-registers, and the task that was cut succeeds when re-run once
     her heartbeat no longer says busy (the safe state's fold may still run).
A failed run copies the hosts' logs to test_results/multihost.
Each check line carries ``t``, the wall seconds since the checks began (where the time goes).
Where namespaces cannot be created (not root, no CAP_NET_ADMIN) the test is skipped with that
reason (pytest skip: counted as skipped, never as passed). Everything it starts is ended by
process group; the namespaces are deleted.
"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import pytest

from ros_helpers.processes import start_group, stop_group

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SUBNET = "169.254.10."
IP = {"lab": SUBNET + "1", "rose": SUBNET + "2", "dummy": SUBNET + "3", "sim": SUBNET + "4"}
DRV = {"sim": "169.254.20.1", "rose": "169.254.20.2"}   # the direct sim <-> rose link
MASTER = "http://%s:11311" % IP["lab"]
SAFE_S = 10.0        # SPEC §10: safe within 10 s of losing the link
FOLD_TOL = 0.05      # rad per joint: "folded"
# the scene (map x, y, yaw; lab_sim's spawn, Rose's odometry start): the eraser where Rose's
# pickup spot for it puts her arm base at (2.0, 2.3), 1.15 m in front of Dummy's (2.0, 3.45),
# inside the wall camera's calibrated spots (y <= 2.35, not one of them) and clear of the
# distractors; Rose facing the east wall (SPEC §2) 0.2 m behind that, so that her drives (to the
# eraser, then holding it towards Dummy) are short - the expensive part of the full demo
OBJECT = (1.75, 2.3, 0.4)
ROSE = (2.35, 2.3, math.pi)
TIDY_UP_TIMEOUT = 360.0     # s wall: the task alone takes ~40 s on an idle machine
# a Rose sequence with Dummy raised: the link is cut in its 3rd step; re-run after the outage
LONG_TASK = """
task: rose_long
steps:
  - {agent: dummy, action: candle}
  - {agent: rose, action: candle}
  - {agent: rose, action: move_joints, params: {q: [2.0, 1.13, -2.1, 1.79, 2.0]}}
  - {agent: rose, action: candle}
  - {agent: rose, action: fold}
"""


def sh(*args, check=True):
    return subprocess.run(list(args), check=check, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, timeout=30)


# ---- inside the lab namespace: a ROS node doing the checks ---------------------------------------
def inside(prefix):

    import rospy
    from sensor_msgs.msg import JointState

    import rats_ik
    from rats.ros_io.client import RatsClient
    from rats.errors import RatsError

    from rats.ros_io.memory_client import CoreMemory
    from rats_lab import scenario
    from rats_lab.ros_io import GroundTruth, lab_config   # (lab_sim.world would import pybullet: seconds)

    t_start = time.monotonic()

    def out(**kw):
        print(json.dumps(dict(kw, t=round(time.monotonic() - t_start, 1))), flush=True)

    rospy.init_node("multihost_check", disable_signals=True)
    client = RatsClient(connect_timeout=30.0)
    cfg = lab_config()
    truth = GroundTruth(cfg["object"]["size"][2])
    joints = {}

    def on_js(robot):
        def cb(msg):
            q = dict(zip(msg.name, msg.position))
            if all("arm_joint_%d" % i in q for i in range(1, 6)):
                joints[robot] = ([q["arm_joint_%d" % i] for i in range(1, 6)], time.monotonic())
        return cb
    subs = [rospy.Subscriber("/%s/arm_1/joint_states" % r, JointState, on_js(r), queue_size=5) for r in ("rose", "dummy")]

    def registry():
        try:
            return client.call("rats_core", "members", {}, timeout=5.0)["members"]
        except RatsError:
            return {}

    def wait(pred, timeout, period=0.2):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            v = pred()
            if v:
                return v
            time.sleep(period)
        return None

    want = set(scenario.MEMBERS)
    reg = wait(lambda: (lambda r: r if want <= {m for m, v in r.items() if v.get("alive")} else None)(registry()), 90.0)
    out(check="registered", ok=bool(reg), members=sorted(registry()))
    if not reg:
        return

    # ---- the tidy-up across the hosts: find, fetch, hand over, put away ----
    at_spot = wait(lambda: (lambda p: p and abs(p[0] - OBJECT[0]) < 0.01 and abs(p[1] - OBJECT[1]) < 0.01)(
        truth.object_pose()), 30.0)
    report = scenario.run(cfg, client, CoreMemory(timeout=10.0), ground_truth=truth.object_xy,
                          timeout=TIDY_UP_TIMEOUT, log=lambda m: None, object_truth=truth.object_pose,
                          sim_time=rospy.get_time)
    mx = report["metrics"] or {}
    handover = scenario.last_handover(report.get("task_result") or {}, CoreMemory(timeout=10.0)) or {}
    out(check="tidy_up_across_hosts", ok=bool(at_spot and report["ok"] and mx.get("result") == "ok"
                                              and handover.get("giver") == "rose" and handover.get("receiver") == "dummy"
                                              and mx.get("k") == scenario.K_EXPECTED["give"]),
        giver=handover.get("giver"), receiver=handover.get("receiver"), k=mx.get("k"), j=mx.get("j"),
        final_error_cm=None if mx.get("final_error_m") is None else round(100 * mx["final_error_m"], 2),
        seconds=mx.get("t_s") and round(mx["t_s"], 1), report=scenario.format_report(report))

    def run(task, timeout=120.0):
        t0 = time.monotonic()
        env = client.call_envelope("rats_core", "run_task", {"task": task}, timeout=timeout)
        return env["header"]["error_code"], env["header"].get("error_message", ""), time.monotonic() - t0

    # ---- cut Rose's link mid-task: once she has reached candle (her task's 2nd step), as her arm
    # swings from there towards j1 = 2.0 (3rd step), so that her safe state is a motion of its own
    box = {}
    th = threading.Thread(target=lambda: box.update(r=run(LONG_TASK, 180.0)), daemon=True)
    th.start()

    def near(robot, q, tol):
        js = joints.get(robot)
        return js is not None and max(abs(a - b) for a, b in zip(js[0], q)) < tol
    moving = wait(lambda: near("rose", rats_ik.CANDLE, 0.05), 90.0, 0.02) and \
        wait(lambda: joints["rose"][0][0] < rats_ik.CANDLE[0] - 0.3, 60.0, 0.02)
    t_cut = time.monotonic()
    sh("ip", "-n", prefix + "rose", "link", "set", prefix + "r0", "down")
    out(check="link_cut", ok=bool(moving))

    def folded(robot):
        return near(robot, rats_ik.FOLD, FOLD_TOL) and time.monotonic() - joints[robot][1] < 1.0
    safe_at = {}
    deadline = t_cut + SAFE_S + 5.0
    while time.monotonic() < deadline and len(safe_at) < 2:
        for r in ("rose", "dummy"):
            if r not in safe_at and folded(r):
                safe_at[r] = round(time.monotonic() - t_cut, 2)
        time.sleep(0.05)
    out(check="safe_after_cut", ok=all(safe_at.get(r, 99) <= SAFE_S for r in ("rose", "dummy")), safe_s=safe_at,
        rose_q=joints.get("rose", [None])[0], dummy_q=joints.get("dummy", [None])[0])
    th.join(60.0)
    code, msg, dt = box.get("r", (None, "no result", 0))
    out(check="member_lost", ok=code == 9 and "rose" in msg, code=code, message=msg)

    # ---- link back: Rose re-registers, the task runs again ----
    sh("ip", "-n", prefix + "rose", "link", "set", prefix + "r0", "up")
    t_up = time.monotonic()
    back = wait(lambda: registry().get("rose", {}).get("alive"), 30.0)
    out(check="rose_back", ok=bool(back), seconds=round(time.monotonic() - t_up, 1))
    # as an operator would: re-trigger once Rose has finished what the outage left running
    # (her last step's announcement to the light may still be waiting for its answer)
    idle = wait(lambda: registry().get("rose", {}).get("state") in ("idle", "safe"), 60.0)
    out(check="rose_idle", ok=bool(idle), seconds=round(time.monotonic() - t_up, 1),
        state=registry().get("rose", {}).get("state"))
    code, msg, dt = run(LONG_TASK, 180.0)
    out(check="task_after_reconnect", ok=code == 0, code=code, message=msg, seconds=round(dt, 1))
    for s in subs:
        s.unregister()


# ---- outside: network, hosts, teardown ---------------------------------------------------------
class Network:
    """The four namespaces, the bridge and the links; ``close()`` deletes them."""

    def __init__(self, prefix):
        self.p = prefix
        self.ns = {h: prefix + h for h in ("lab", "rose", "dummy", "sim")}
        self.made = []

    def ip(self, host, *args):
        return sh("ip", "-n", self.ns[host], *args)

    def up(self):
        p = self.p
        for h, ns in self.ns.items():
            sh("ip", "netns", "add", ns)
            self.made.append(ns)
            self.ip(h, "link", "set", "lo", "up")
        self.ip("lab", "link", "add", p + "br", "type", "bridge")
        self.ip("lab", "addr", "add", IP["lab"] + "/24", "dev", p + "br")
        self.ip("lab", "link", "set", p + "br", "up")
        for h, tag in (("rose", "r"), ("dummy", "d"), ("sim", "s")):
            a, b = p + tag + "0", p + tag + "1"        # a: in the host, b: the switch port in lab
            sh("ip", "link", "add", a, "netns", self.ns[h], "type", "veth", "peer", "name", b, "netns", self.ns["lab"])
            self.ip(h, "addr", "add", IP[h] + "/24", "dev", a)
            self.ip(h, "link", "set", a, "up")
            self.ip("lab", "link", "set", b, "master", p + "br")
            self.ip("lab", "link", "set", b, "up")
        # the direct sim <-> rose link; each side reaches the other's switch address through it
        sh("ip", "link", "add", p + "sr", "netns", self.ns["sim"], "type", "veth", "peer", "name", p + "rs",
           "netns", self.ns["rose"])
        self.ip("sim", "addr", "add", DRV["sim"] + "/30", "dev", p + "sr")
        self.ip("rose", "addr", "add", DRV["rose"] + "/30", "dev", p + "rs")
        self.ip("sim", "link", "set", p + "sr", "up")
        self.ip("rose", "link", "set", p + "rs", "up")
        self.ip("sim", "route", "add", IP["rose"] + "/32", "dev", p + "sr")
        self.ip("rose", "route", "add", IP["sim"] + "/32", "dev", p + "rs")
        for ns in self.ns.values():   # replies may come back over the other link
            sh("ip", "netns", "exec", ns, "sh", "-c",
               "for f in /proc/sys/net/ipv4/conf/*/rp_filter; do echo 0 > $f; done", check=False)

    def close(self):
        for ns in self.made:
            sh("ip", "netns", "del", ns, check=False)


def can_make_namespaces():
    """'' if this machine can build the test network, else why not (the test is then skipped)."""
    if os.geteuid() != 0:
        return "needs root (CAP_NET_ADMIN) to create network namespaces"
    if shutil.which("ip") is None:
        return "no 'ip' command (Debian package iproute2)"
    try:
        if os.stat("/").st_ino != os.stat("/proc/1/root/.").st_ino or \
                os.stat("/").st_dev != os.stat("/proc/1/root/.").st_dev:
            # ip netns bind-mounts /run/netns, which would pin the chroot's tree after the test
            return "running in a chroot: network namespaces would leave /run/netns mounted in it"
    except OSError:
        pass
    probe = "ratsprobe%d" % os.getpid()
    try:
        r = sh("ip", "netns", "add", probe, check=False)
        if r.returncode != 0:
            return "cannot create network namespaces here: %s" % r.stdout.strip()
        for cmd in (("ip", "-n", probe, "link", "add", "pb0", "type", "veth", "peer", "name", "pb1"),
                    ("ip", "-n", probe, "link", "add", "pbr", "type", "bridge"),
                    ("ip", "netns", "exec", probe, "ip", "link", "set", "lo", "up")):
            r = sh(*cmd, check=False)
            if r.returncode != 0:
                return "cannot build a test network here (%s): %s" % (" ".join(cmd[:4]), r.stdout.strip())
        return ""
    except (OSError, subprocess.SubprocessError) as e:
        return "cannot build a test network here: %s" % e
    finally:
        sh("ip", "netns", "del", probe, check=False)


class Hosts:
    """The network and the four hosts' roslaunch processes; ``close()`` ends and deletes them."""

    def __init__(self):
        self.procs = []
        self.tmp = tempfile.mkdtemp(prefix="rats_multihost_")
        self.prefix = "rh%d" % (os.getpid() % 100000)
        self.net = Network(self.prefix)

    def start_hosts(self):
        self.start("lab", ["roslaunch", "rats_lab", "host_lab.launch", "sim:=false", "sim_time:=true",  # + master
                           "memory_file:=" + os.path.join(self.tmp, "memory.json")])
        self.wait_param("/rosdistro")
        rose = ["rose_x:=%r" % ROSE[0], "rose_y:=%r" % ROSE[1], "rose_yaw:=%r" % ROSE[2]]
        self.start("sim", ["roslaunch", "--wait", "rats_lab", "host_lab.launch", "core:=false", "hawk:=false",
                           "seed:=3", "real_time_factor:=2.0", "object_x:=%r" % OBJECT[0], "object_y:=%r" % OBJECT[1],
                           "object_yaw:=%r" % OBJECT[2]] + rose)
        # at once, as lab.launch starts its nodes: each host sets /use_sim_time before its nodes start
        self.start("rose", ["roslaunch", "--wait", "rats_lab", "host_rose.launch", "sim_time:=true"] + rose)
        self.start("dummy", ["roslaunch", "--wait", "rats_lab", "host_dummy.launch", "sim_time:=true"])

    def env(self, host):
        e = dict(os.environ, ROS_MASTER_URI=MASTER, ROS_IP=IP[host], ROS_HOSTNAME=IP[host],
                 ROS_HOME=os.path.join(self.tmp, host))
        os.makedirs(e["ROS_HOME"], exist_ok=True)
        return e

    def start(self, host, args):
        cmd = ["ip", "netns", "exec", self.net.ns[host]] + args
        p = start_group(cmd, os.path.join(self.tmp, host + ".log"), env=self.env(host), append=True)
        self.procs.append(p)
        return p

    def in_lab(self, *args, timeout=30):
        return subprocess.run(["ip", "netns", "exec", self.net.ns["lab"]] + list(args), env=self.env("lab"),
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=timeout)

    def wait_param(self, name, timeout=90.0):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.in_lab("rosparam", "get", name, timeout=10).returncode == 0:
                return
            time.sleep(0.5)
        raise AssertionError("%s not on the lab's master within %.0f s" % (name, timeout))

    def logs(self):
        out = {}
        for h in ("lab", "sim", "rose", "dummy"):
            f = os.path.join(self.tmp, h + ".log")
            if os.path.exists(f):
                with open(f, errors="replace") as fh:
                    out[h] = fh.read()[-3000:]
        return out

    def keep_logs(self):
        """Copy every host's logs (roslaunch output, ROS_HOME/log) to test_results/multihost for the
        post-mortem of a failed run; -> that directory."""
        dest = os.path.join(ROOT, "test_results", "multihost")
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(self.tmp, dest, ignore=shutil.ignore_patterns("*.json", "rats"), dirs_exist_ok=True)
        return dest

    def close(self):
        # the three hosts at once (each roslaunch waits for its nodes), the master's last
        lab, others = self.procs[:1], self.procs[1:]
        threads = [threading.Thread(target=stop_group, args=(p, 15.0)) for p in others]
        for t in threads:
            t.start()
        for t in threads:
            t.join(60.0)
        for p in lab:
            stop_group(p, 15.0)
        self.net.close()
        shutil.rmtree(self.tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def hosts():
    why_not = can_make_namespaces()
    if why_not:
        pytest.skip(why_not)
    h = Hosts()
    try:
        try:
            h.net.up()
        except subprocess.CalledProcessError as e:
            pytest.skip("network setup failed: %s" % e.stdout)
        h.start_hosts()
        yield h
    finally:
        h.close()


@pytest.mark.timeout(900)   # the runner's default 300 s covers fixture set-up too; the inside run has its own bound
def test_multihost_tidy_up_link_loss_and_recovery(hosts):
    r = hosts.in_lab(sys.executable, os.path.abspath(__file__), "--inside", hosts.prefix, timeout=660)
    checks = {}
    for line in r.stdout.splitlines():
        try:
            d = json.loads(line)
        except ValueError:
            continue
        if isinstance(d, dict) and "check" in d:
            checks[d["check"]] = d
    print("\n".join(json.dumps(c) for c in checks.values()))
    for name in ("registered", "tidy_up_across_hosts", "link_cut", "safe_after_cut", "member_lost", "rose_back",
                 "rose_idle", "task_after_reconnect"):
        if name not in checks or not checks[name]["ok"]:
            kept = hosts.keep_logs()
        assert name in checks, "check %s did not run (logs in %s); inside output:\n%s\nlogs: %s" % (
            name, kept, r.stdout[-3000:], json.dumps(hosts.logs())[-6000:])
        assert checks[name]["ok"], "%s failed (logs in %s): %s" % (name, kept, json.dumps(checks[name]))


if __name__ == "__main__":
    if "--inside" in sys.argv:
        inside(sys.argv[sys.argv.index("--inside") + 1])
