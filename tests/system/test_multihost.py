"""System test (pytest, own masters): the lab on three hosts (issue 12 item 4, SPEC §10 "Several hosts").

Hosts are Linux network namespaces joined by veth pairs on 169.254.0.0/16 (a bridge in the lab
host's namespace is the switch):

    lab   169.254.10.1  master, rats_core, hawk          (rats_lab host_lab.launch sim:=false)
    rose  169.254.10.2  rose, eye (+ base_guard)          (rats_lab host_rose.launch)
    dummy 169.254.10.3  dummy (+ signal_light)            (rats_lab host_dummy.launch)
    sim   169.254.10.4  lab_sim + robot_state_publishers  (rats_lab host_lab.launch core:=false hawk:=false)

The simulator stands for the robots' own hardware: on the real robots each youBot driver runs on
its robot's PC, so Rose's WLAN going down does not cut Rose from her driver. Here the simulator
has a namespace of its own with a second, direct link to Rose ("Rose's EtherCAT"): cutting Rose's
switch link (``ip link set … down`` in her namespace) cuts her from the master, the core and Dummy
but not from her (simulated) driver.

The test (the outer pytest process) builds the network, starts the hosts with ``ip netns exec``, and runs its checks as a ROS node inside the
lab namespace (this file with ``--inside``), which prints one JSON line per check:
  1. every member registers with the core across the hosts, and a task using both arms succeeds;
  2. Rose's link is cut mid-task: the core reports MEMBER_LOST for rose, both arms reach a safe
     state (folded: both grippers are empty) within 10 s of the cut (joint states);
  3. with the link back Rose re-registers, and the task succeeds when re-run.
Where namespaces cannot be created (not root, no CAP_NET_ADMIN) the test is skipped with that
reason (pytest skip: counted as skipped, never as passed). Everything it starts is ended by
process group; the namespaces are deleted.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import pytest

from rats.testing import start_group, stop_group

SUBNET = "169.254.10."
IP = {"lab": SUBNET + "1", "rose": SUBNET + "2", "dummy": SUBNET + "3", "sim": SUBNET + "4"}
DRV = {"sim": "169.254.20.1", "rose": "169.254.20.2"}   # the direct sim <-> rose link
MASTER = "http://%s:11311" % IP["lab"]
SAFE_S = 10.0        # SPEC §10: safe within 10 s of losing the link
FOLD_TOL = 0.05      # rad per joint: "folded"

BOTH_ARMS_TASK = """
task: both_arms
steps:
  - parallel:
      - {agent: rose, action: candle}
      - {agent: dummy, action: candle}
  - parallel:
      - {agent: rose, action: fold}
      - {agent: dummy, action: fold}
"""
# a long Rose sequence with Dummy raised: the link is cut while it runs
LONG_TASK = """
task: rose_long
steps:
  - {agent: dummy, action: candle}
  - {agent: rose, action: candle}
  - {agent: rose, action: move_joints, params: {q: [2.0, 1.13, -2.1, 1.79, 2.0]}}
  - {agent: rose, action: candle}
  - {agent: rose, action: move_joints, params: {q: [3.9, 1.13, -2.1, 1.79, 3.9]}}
  - {agent: rose, action: candle}
  - {agent: rose, action: move_joints, params: {q: [2.0, 1.13, -2.1, 1.79, 2.0]}}
  - {agent: rose, action: fold}
"""


def sh(*args, check=True):
    return subprocess.run(list(args), check=check, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          universal_newlines=True, timeout=30)


# ---- inside the lab namespace: a ROS node doing the checks ---------------------------------------
def inside(prefix):
    import threading

    import rospy
    from sensor_msgs.msg import JointState

    import rats_ik
    from rats.client import RatsClient
    from rats.errors import RatsError

    def out(**kw):
        print(json.dumps(kw), flush=True)

    rospy.init_node("multihost_check", disable_signals=True)
    client = RatsClient(connect_timeout=30.0)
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

    want = {"hawk", "eye", "dummy", "rose"}
    reg = wait(lambda: (lambda r: r if want <= {m for m, v in r.items() if v.get("alive")} else None)(registry()), 90.0)
    out(check="registered", ok=bool(reg), members=sorted(registry()))
    if not reg:
        return

    def run(task, timeout=120.0):
        t0 = time.monotonic()
        env = client.call_envelope("rats_core", "run_task", {"task": task}, timeout=timeout)
        return env["header"]["error_code"], env["header"].get("error_message", ""), time.monotonic() - t0

    code, msg, dt = run(BOTH_ARMS_TASK)
    out(check="task_across_hosts", ok=code == 0, code=code, message=msg, seconds=round(dt, 1))

    # ---- cut Rose's link mid-task ----
    box = {}
    th = threading.Thread(target=lambda: box.update(r=run(LONG_TASK, 180.0)), daemon=True)
    th.start()
    moving = wait(lambda: joints.get("rose") and joints["rose"][0][1] > 0.5, 60.0, 0.05)  # rose lifting
    time.sleep(1.0)
    t_cut = time.monotonic()
    sh("ip", "-n", prefix + "rose", "link", "set", prefix + "r0", "down")
    out(check="link_cut", ok=bool(moving))

    def folded(robot):
        q = joints.get(robot)
        return q is not None and time.monotonic() - q[1] < 1.0 and \
            max(abs(a - b) for a, b in zip(q[0], rats_ik.FOLD)) < FOLD_TOL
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
    code, msg, dt = run(BOTH_ARMS_TASK)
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
        self.start("lab", ["roslaunch", "rats_lab", "host_lab.launch", "sim:=false",   # starts the master
                           "memory_file:=" + os.path.join(self.tmp, "memory.json")])
        self.wait_param("/rosdistro")
        self.start("sim", ["roslaunch", "--wait", "rats_lab", "host_lab.launch", "core:=false", "hawk:=false",
                           "seed:=3", "real_time_factor:=2.0"])
        self.wait_param("/use_sim_time")
        self.start("rose", ["roslaunch", "--wait", "rats_lab", "host_rose.launch"])
        self.start("dummy", ["roslaunch", "--wait", "rats_lab", "host_dummy.launch"])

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

    def close(self):
        for p in reversed(self.procs):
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


def test_multihost_task_link_loss_and_recovery(hosts):
    r = hosts.in_lab(sys.executable, os.path.abspath(__file__), "--inside", hosts.prefix, timeout=420)
    checks = {}
    for line in r.stdout.splitlines():
        try:
            d = json.loads(line)
        except ValueError:
            continue
        if isinstance(d, dict) and "check" in d:
            checks[d["check"]] = d
    print("\n".join(json.dumps(c) for c in checks.values()))
    for name in ("registered", "task_across_hosts", "link_cut", "safe_after_cut", "member_lost", "rose_back",
                 "rose_idle", "task_after_reconnect"):
        assert name in checks, "check %s did not run; inside output:\n%s\nlogs: %s" % (
            name, r.stdout[-3000:], json.dumps(hosts.logs())[-6000:])
        assert checks[name]["ok"], "%s failed: %s" % (name, json.dumps(checks[name]))


if __name__ == "__main__":
    if "--inside" in sys.argv:
        inside(sys.argv[sys.argv.index("--inside") + 1])
