#!/usr/bin/env python3
"""`make demo`: launch the lab headless, run the tidy-up end to end, print and draw the report.

It starts `roslaunch rats_lab lab.launch` (its own master on a free loopback port, simulator,
robot state publishers, rats_core and every member) with an empty global memory, runs the
scenario driver (`rosrun rats_lab tidy_up`: object data and target into memory, then the task
file `src/rats_lab/tasks/tidy_up.yaml` through the core), prints each step with its time and
k, j, ι and the final error (ground truth, report only), writes `demo_report.png` at the
repository root (rats_lab.report_plot) and shuts the lab down again. The exit code is the
scenario's: 0 only when the object was put away at its target.
Options: --seed N, --object X Y (spawn in map, m), --variant give|take|rendezvous,
--real-time-factor X, --gui, --keep (leave the lab running until Ctrl-C), --png PATH.
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from ros_helpers.processes import free_port, stop_group as stop

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def wait_for_master(uri, lab, timeout):
    import rosgraph
    master = rosgraph.Master("/rats_demo", master_uri=uri)
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and lab.poll() is None:
        if master.is_online():
            return True
        time.sleep(0.2)
    return False


def draw(report_path, png):
    """demo_report.png from the scenario's JSON report; 0, or 1 when it cannot be drawn."""
    import json
    try:
        from rats_lab.report_plot import draw as draw_report
        with open(report_path) as f:
            draw_report(json.load(f), png)
    except Exception as e:  # the picture is part of the demo: say why it is missing
        print("[demo] could not draw %s: %s" % (png, e), flush=True)
        return 1
    print("[demo] report picture: %s" % png, flush=True)
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--object", type=float, nargs=2, metavar=("X", "Y"), help="object spawn in map (m); default lab.yaml's")
    parser.add_argument("--variant", choices=("give", "take", "rendezvous"), help="handover variant (default: the task file's, give)")
    parser.add_argument("--real-time-factor", type=float, default=1.0, help="lab_sim's real-time factor (0 = as fast as possible)")
    parser.add_argument("--timeout", type=float, default=600.0, help="s: bound of the scenario")
    parser.add_argument("--png", default=os.path.join(ROOT, "demo_report.png"), help="the report picture")
    parser.add_argument("--gui", action="store_true", help="pybullet GUI (needs a display)")
    parser.add_argument("--keep", action="store_true", help="keep the lab running after the scenario")
    args = parser.parse_args()

    if os.path.exists(args.png):     # never leave a stale picture of an earlier run
        os.remove(args.png)
    work = tempfile.mkdtemp(prefix="rats_demo_")
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_HOME=os.path.join(work, "ros_home"),
               ROS_IP=os.environ.get("ROS_IP", "127.0.0.1"))
    log = open(os.path.join(work, "roslaunch.log"), "w")
    print("[demo] launching the lab headless: roslaunch rats_lab lab.launch seed:=%d (master :%d, logs %s)"
          % (args.seed, port, work), flush=True)
    launch_args = ["seed:=%d" % args.seed, "gui:=%s" % str(args.gui).lower(),
                   "memory_file:=%s" % os.path.join(work, "memory.json"), "real_time_factor:=%g" % args.real_time_factor]
    if args.object:
        launch_args += ["object_x:=%g" % args.object[0], "object_y:=%g" % args.object[1]]
    lab = subprocess.Popen(["roslaunch", "-p", str(port), "rats_lab", "lab.launch"] + launch_args,
                           env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                           start_new_session=True)
    rc = 1
    try:
        report = os.path.join(work, "report.json")
        t0 = time.monotonic()
        if not wait_for_master(env["ROS_MASTER_URI"], lab, 60.0):
            print("[demo] no ROS master within 60 s; see %s" % log.name)
            return 1
        cmd = ["rosrun", "rats_lab", "tidy_up", "_report_file:=%s" % report, "_timeout:=%g" % args.timeout]
        if args.variant:
            cmd.append("_variant:=%s" % args.variant)
        try:
            rc = subprocess.run(cmd, env=env, timeout=args.timeout + 120).returncode
        except subprocess.TimeoutExpired:
            print("[demo] the scenario did not finish within %.0f s" % (args.timeout + 120))
        if os.path.exists(report):
            rc = draw(report, args.png) or rc
        print("[demo] scenario finished in %.0f s with exit code %d; report %s, lab log %s"
              % (time.monotonic() - t0, rc, report, log.name), flush=True)
        if lab.poll() is not None:
            print("[demo] the lab exited early (code %s); see %s" % (lab.returncode, log.name))
            rc = rc or 1
        if args.keep and rc == 0:
            print("[demo] lab still running (ROS_MASTER_URI=%s); Ctrl-C to stop" % env["ROS_MASTER_URI"])
            try:
                lab.wait()
            except KeyboardInterrupt:
                pass
    finally:
        stop(lab)
        log.close()
    return rc


if __name__ == "__main__":
    sys.exit(main())
