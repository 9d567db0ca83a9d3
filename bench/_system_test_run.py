"""The system test's runs (bench/system_test.py): one run = one fresh lab.

:func:`run_one` starts `roslaunch rats_lab lab.launch` on its own free loopback port (its own
memory file, ROS_HOME and TMPDIR in the run's directory), runs `rosrun rats_lab tidy_up` against
it, reads the report and the CPU seconds of every process of the lab (from /proc), then ends the
lab's whole process tree at once (:func:`end_tree`). :func:`run_series` does that for every run and
turns each into its row (_system_test_row.make_row), logging one line a run.
"""
import glob
import json
import os
import shutil
import signal
import subprocess
import threading
import time
from concurrent.futures import ThreadPoolExecutor

from ros_helpers.processes import free_port, start_group, stop_group, wait_until

from _system_test_report import fmt
from _system_test_row import make_row

MASTER_S = 120.0        # s wall for the lab's ROS master to answer
DRIVER_EXTRA_S = 180.0  # s wall the tidy-up driver may take beyond its own ~timeout (member start-up)


# ---- a lab's processes, from /proc (ROS-free) -----------------------------------------------------
def node_name(cmdline):
    """A ROS process's name from its command line (``__name:=x``, else roslaunch / rosmaster / the
    program's base name)."""
    for a in cmdline:
        if a.startswith("__name:="):
            return a.split(":=", 1)[1]
    for a in cmdline:
        b = os.path.basename(a)
        if b in ("roslaunch", "rosmaster", "rosout", "tidy_up"):
            return b
    return os.path.basename(cmdline[0]) if cmdline else "?"


def processes(proc="/proc"):
    """{pid: (ppid, command line, CPU seconds)} of every live process (read from /proc)."""
    tick = float(os.sysconf("SC_CLK_TCK"))
    out = {}
    for pid in os.listdir(proc):
        if not pid.isdigit():
            continue
        try:
            with open(os.path.join(proc, pid, "stat")) as f:
                stat = f.read()
            with open(os.path.join(proc, pid, "cmdline"), "rb") as f:
                cmd = [a.decode(errors="replace") for a in f.read().split(b"\0") if a]
        except OSError:
            continue
        fields = stat[stat.rindex(")") + 2:].split()   # from field 3 (state) on
        out[int(pid)] = (int(fields[1]), cmd, (int(fields[11]) + int(fields[12])) / tick)
    return out


def descendants(root, procs=None):
    """``root`` and every live process below it (roslaunch puts each node into its own session, so
    its process group misses them)."""
    procs = processes() if procs is None else procs
    keep, todo = set(), [int(root)]
    while todo:
        p = todo.pop()
        if p not in keep:
            keep.add(p)
            todo += [c for c, (pp, _, _) in procs.items() if pp == p]
    return {p for p in keep if p in procs}


def tree_cpu(root, procs=None):
    """{process name: CPU seconds (user + system) so far} of ``root`` and its live descendants."""
    procs = processes() if procs is None else procs
    out = {}
    for p in descendants(root, procs):
        name = node_name(procs[p][1])
        out[name] = out.get(name, 0.0) + procs[p][2]
    return out


def end_tree(root, grace=0.5, marker=None):
    """End ``root`` and all its descendants at once: SIGTERM to every one, SIGKILL to what is left
    after ``grace`` s. A run's lab is discarded after its report is written (the memory file is
    written atomically), and roslaunch's orderly SIGINT shut-down (every node unregistering each
    topic with a loaded master) took a median 9.8 s a run; rospy takes SIGTERM the same slow way
    (3.3 s with a 3 s grace). ``marker``: a text every process of the run has in its command line
    (the run's log directory) - a node whose roslaunch ended first is re-parented to init and no
    longer a descendant (one rosout outlived its run that way). Returns the pids still alive (none
    expected)."""
    pids = set()
    for sig, wait in ((signal.SIGTERM, grace), (signal.SIGKILL, 10.0)):
        pids |= descendants(root) | (marked(marker) if marker else set())
        for p in pids:
            try:
                os.kill(p, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            pids = {p for p in pids if os.path.exists("/proc/%d" % p) and not _zombie(p)}
            if not pids:
                return set()
            time.sleep(0.05)
    return pids


def marked(marker):
    """The live pids whose command line contains ``marker`` (from /proc; this process excluded)."""
    found = set()
    for name in os.listdir("/proc"):
        if name.isdigit() and int(name) != os.getpid():
            try:
                with open("/proc/%s/cmdline" % name, "rb") as f:
                    if marker.encode() in f.read():
                        found.add(int(name))
            except OSError:
                pass
    return found


def _zombie(pid):
    try:
        with open("/proc/%d/stat" % pid) as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return False


# ---- one run = one fresh lab ---------------------------------------------------------------------
def _wait_master(uri, proc, timeout):
    """True once the master at ``uri`` answers, False if ``proc`` (the lab) ended first or
    ``timeout`` s passed."""
    import rosgraph
    master = rosgraph.Master("/system_test", master_uri=uri)

    def state():
        if proc.poll() is not None:
            return "ended"
        try:
            return "online" if master.is_online() else None
        except Exception:  # noqa: BLE001 - not up yet
            return None
    return wait_until(state, timeout, period=0.1) == "online"


_DIRS = threading.Lock()         # run_dir and free_port for labs started side by side (--jobs)
_PORTS = set()


def run_dir(work, run, tag=""):
    """The run's own directory below ``work`` (run03, a repetition run03_2, ...; ``tag`` first, e.g.
    thesis_run03, when one call runs several pipelines), created."""
    base = os.path.join(work, "%srun%02d" % (tag + "_" if tag else "", run))
    with _DIRS:
        d, n = base, 1
        while os.path.exists(d):      # --repeat: each repetition its own logs
            n += 1
            d = "%s_%d" % (base, n)
        os.makedirs(d)
    return d


def lab_port():
    """A free loopback port no other lab of this series was given (labs side by side each ask at once)."""
    with _DIRS:
        for _ in range(100):
            port = free_port()
            if port not in _PORTS:
                _PORTS.add(port)
                return port
    raise RuntimeError("no free port")


def lab_command(spec, args, port, d, bag_dir=None):
    """The roslaunch command of the run's lab: its seed, noise, speed, placement, pipeline (the spec's,
    else --pipeline) and memory file; with ``bag_dir`` the lab records its rosbag there."""
    ox, oy, oyaw = spec["object"]
    rx, ry, ryaw = spec["start"]
    return ["roslaunch", "-p", str(port), "rats_lab", "lab.launch", "seed:=%d" % spec["lab_seed"],
            "noise:=%s" % ("true" if args.noise == "on" else "false"), "real_time_factor:=%g" % args.rtf,
            "object_x:=%.4f" % ox, "object_y:=%.4f" % oy, "object_yaw:=%.4f" % oyaw,
            "rose_x:=%.4f" % rx, "rose_y:=%.4f" % ry, "rose_yaw:=%.6f" % ryaw,
            "pipeline:=%s" % spec.get("pipeline", args.pipeline), "memory_file:=%s" % os.path.join(d, "memory.json")] + (
                ["record:=true", "bag_dir:=%s" % bag_dir] if bag_dir else [])


def run_one(spec, args, work, log):
    """One run in a fresh lab: -> dict(report or None, wall s (launch start to the driver's end),
    startup s, teardown s, cpu {process: s}, error text or None, bags: the run's bag files (with
    --bags failed|all; closed before the lab ends))."""
    d = run_dir(work, spec["run"], spec.get("tag", ""))
    bag_dir = os.path.join(d, "bag") if getattr(args, "bags", "none") != "none" else None
    if bag_dir:
        os.makedirs(bag_dir)
    port = lab_port()
    # TMPDIR: what the lab's nodes put in temporary files stays in the run's directory (they are
    # ended without their clean-up, end_tree)
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1",
               ROS_HOSTNAME="127.0.0.1", ROS_HOME=os.path.join(d, "ros_home"), TMPDIR=d)
    lab_log, report_file = os.path.join(d, "roslaunch.log"), os.path.join(d, "report.json")
    res = {"report": None, "wall": None, "startup": None, "teardown": None, "cpu": None, "error": None, "bags": []}
    t0 = time.monotonic()
    lab = start_group(lab_command(spec, args, port, d, bag_dir), lab_log, env=env)
    try:
        if not _wait_master(env["ROS_MASTER_URI"], lab, MASTER_S):
            res["error"] = "no ROS master within %.0f s (%s)" % (MASTER_S, lab_log)
            return res
        res["error"] = _drive(spec, args, env, report_file, os.path.join(d, "tidy_up.log"))
        res["wall"] = time.monotonic() - t0
        res["cpu"] = tree_cpu(lab.pid)
        if lab.poll() is not None:
            res["error"] = "the lab exited early (code %s, %s)" % (lab.returncode, lab_log)
    finally:
        if bag_dir:
            res["bags"] = close_bags(lab.pid, bag_dir)
        res["teardown"] = _end_lab(lab, d, spec["run"], log)
    return _read_report(res, report_file, d)


# ---- the run's rosbag (lab.launch record:=true) --------------------------------------------------
def close_bags(root, bag_dir, timeout=20.0):
    """Stop the lab's recorder (SIGINT: rosbag record closes and indexes its bag; end_tree's SIGTERM
    would leave an unindexed ``.bag.active``) and wait until no bag in ``bag_dir`` is active; -> the
    bag files (an active one left over is listed too: `rosbag reindex` repairs it)."""
    procs = processes()
    for p in descendants(root, procs):
        if node_name(procs[p][1]) == "record":
            try:
                os.kill(p, signal.SIGINT)
            except ProcessLookupError:
                pass
    wait_until(lambda: not glob.glob(os.path.join(bag_dir, "*.active")) or None, timeout, period=0.1)
    return sorted(glob.glob(os.path.join(bag_dir, "*.bag")) + glob.glob(os.path.join(bag_dir, "*.active")))


def keep_bags(bags, mode, result, dest, name):
    """--bags bookkeeping: keep the run's ``bags`` in ``dest`` as ``name``.bag (name_1.bag, ... for
    split parts) when ``mode`` is all, or failed and the run's ``result`` is not ok; delete them
    otherwise. -> the kept paths."""
    keep = mode == "all" or (mode == "failed" and result != "ok")
    out = []
    for i, b in enumerate(sorted(bags)):
        if not os.path.exists(b):
            continue
        if not keep:
            os.remove(b)
            continue
        os.makedirs(dest, exist_ok=True)
        suffix = ".bag.active" if b.endswith(".active") else ".bag"
        target = os.path.join(dest, "%s%s%s" % (name, "" if i == 0 else "_%d" % i, suffix))
        shutil.move(b, target)
        out.append(target)
    return out


def _drive(spec, args, env, report_file, log_file):
    """Run the tidy-up driver against the lab, bounded; -> why it failed, or None."""
    drv = start_group(["rosrun", "rats_lab", "tidy_up", "_report_file:=%s" % report_file,
                       "_timeout:=%g" % args.timeout, "_variant:=%s" % spec["variant"]], log_file, env=env)
    try:
        drv.wait(timeout=args.timeout + DRIVER_EXTRA_S)   # the driver's own bound + member start-up
    except subprocess.TimeoutExpired:
        return "the tidy-up driver did not end within %.0f s" % (args.timeout + DRIVER_EXTRA_S)
    finally:
        stop_group(drv)
    return None


def _end_lab(lab, d, run, log):
    """End the run's lab (end_tree, every process of the run), log what outlived it; -> the s it took."""
    t1 = time.monotonic()
    left = end_tree(lab.pid, marker=os.path.join(d, "ros_home"))
    try:
        lab.wait(timeout=10.0)
    except subprocess.TimeoutExpired:
        left.add(lab.pid)
    if left:
        log("[system_test] run %d: processes %s did not end" % (run, sorted(left)))
    return time.monotonic() - t1


def _read_report(res, report_file, d):
    """``res`` with the tidy-up's report and the start-up time (wall until the task started)."""
    try:
        with open(report_file) as f:
            res["report"] = json.load(f)
    except (OSError, ValueError) as e:
        res["error"] = res["error"] or "no report (%s; see %s)" % (e, d)
        return res
    m = res["report"].get("metrics") or {}
    if m.get("t_s") is not None and res["wall"] is not None:
        res["startup"] = res["wall"] - float(m["t_s"])
    return res


# ---- the series ----------------------------------------------------------------------------------
def say(line):
    """Print ``line`` at once (run_bench streams the output)."""
    print(line, flush=True)


def run_series(specs, args, opts, work, log=say, run=run_one):
    """Every run of ``specs`` -> their rows in the order of ``specs``, one progress line each through
    ``log`` as a run ends. ``args.jobs`` (1) labs side by side: each run is already its own lab (own
    port, ROS_HOME, TMPDIR and log directory, run_one) and takes its placement and lab seed from its
    spec, so the rows do not depend on the number of jobs, only the wall times do. ``run``: the
    function doing one run (run_one; a fake in the unit tests). With --bags the run's bag is kept in
    --out/bags or deleted (keep_bags) as soon as its row is known."""
    jobs = max(1, int(getattr(args, "jobs", 1) or 1))
    lock = threading.Lock()

    def one(spec):
        res = run(spec, args, work, log)
        row = make_row(spec, res["report"], opts, wall_s=res["wall"], startup_s=res["startup"], error=res["error"],
                       cpu=res["cpu"], teardown_s=res["teardown"])
        if res.get("bags"):
            name = "%srun%02d_lab%d" % (spec.get("tag", "") + "_" if spec.get("tag") else "", spec["run"],
                                        spec["lab_seed"])
            row["bags"] = keep_bags(res["bags"], args.bags, row["result"], os.path.join(args.out, "bags"), name)
        with lock:
            log(progress_line(spec, row))
        return row
    if jobs == 1:
        return [one(spec) for spec in specs]
    with ThreadPoolExecutor(max_workers=jobs) as pool:
        return list(pool.map(one, specs))


def progress_line(spec, row):
    """The line a run logs when it ended: its class, variant, travel, result and figures."""
    return ("[system_test] %srun %2d %-16s %-10s travel (%5.2f, %5.2f) m: %-5s gamma %s cm eta (%s, %s) cm "
            "k_pickup %s j %s k %s iota %s cm t %s s, wall %.0f s (start-up %s s)%s" % (
                spec.get("tag", "") + " " if spec.get("tag") else "", spec["run"], spec["class"], row["variant"], row["travel_x"], row["travel_y"], row["result"],
                fmt(row["gamma_cm"]), fmt(row["eta_x_cm"]), fmt(row["eta_y_cm"]), fmt(row["k_pickup"], "%s"),
                fmt(row["j"], "%s"), fmt(row["k"], "%s"), fmt(row["iota_cm"], "%.2f"), fmt(row["t_s"], "%.0f"),
                row["wall_s"] or 0.0, fmt(row["startup_s"], "%.0f"), "" if row["result"] == "ok" else " - %s %s" % (
                    fmt(row["error_code"], "%s"), row["error_message"] or "")))
