#!/usr/bin/env python3
"""`make demo`: launch the lab headless and run the tidy-up scenario; print the result.

It starts `roslaunch rats_lab lab.launch` (its own master on a free loopback port, simulator,
robot state publishers, rats_core and the members that exist) with an empty global memory,
runs the scenario driver (`rosrun rats_lab tidy_up`: object data into memory, then the task
file `src/rats_lab/tasks/tidy_up.yaml` through the core) and shuts the lab down again.
Options: --seed N, --gui, --keep (leave the lab running until Ctrl-C).
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time
from procs import free_port, stop_group as stop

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


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--gui", action="store_true", help="pybullet GUI (needs a display)")
    parser.add_argument("--keep", action="store_true", help="keep the lab running after the scenario")
    args = parser.parse_args()

    work = tempfile.mkdtemp(prefix="rats_demo_")
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_HOME=os.path.join(work, "ros_home"),
               ROS_IP=os.environ.get("ROS_IP", "127.0.0.1"))
    log = open(os.path.join(work, "roslaunch.log"), "w")
    print("[demo] launching the lab headless: roslaunch rats_lab lab.launch seed:=%d (master :%d, logs %s)"
          % (args.seed, port, work), flush=True)
    lab = subprocess.Popen(["roslaunch", "-p", str(port), "rats_lab", "lab.launch",
                            "seed:=%d" % args.seed, "gui:=%s" % str(args.gui).lower(),
                            "memory_file:=%s" % os.path.join(work, "memory.json")],
                           env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                           start_new_session=True)
    rc = 1
    try:
        report = os.path.join(work, "report.json")
        t0 = time.monotonic()
        if not wait_for_master(env["ROS_MASTER_URI"], lab, 60.0):
            print("[demo] no ROS master within 60 s; see %s" % log.name)
            return 1
        try:
            rc = subprocess.run(["rosrun", "rats_lab", "tidy_up", "_report_file:=%s" % report, "_timeout:=120"],
                                env=env, timeout=300).returncode
        except subprocess.TimeoutExpired:
            print("[demo] the scenario did not finish within 300 s")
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
