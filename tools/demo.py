#!/usr/bin/env python3
"""`make demo`: bring up what the lab has so far and say what it did.

Today the workspace foundation exists: it starts a ROS master on a free loopback port, runs
the RATS action round trip (a tiny JSON action server and a stock SimpleActionClient), shows
the brics_actuator layout a youBot driver expects, and shuts everything down. The tidy-up
scenario (launch/lab.launch + the handover task) replaces this once the lab exists.
"""
import os
import socket
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main():
    lab_launch = os.path.join(ROOT, "launch", "lab.launch")
    if os.path.exists(lab_launch) and os.path.exists(os.path.join(ROOT, "tools", "tidy_up.py")):
        return subprocess.call([sys.executable, os.path.join(ROOT, "tools", "tidy_up.py")])
    print("[demo] the lab (launch/lab.launch) is not built yet; showing the foundation.")
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port,
               ROS_HOME=os.path.join(ROOT, "build", "demo_ros_home"))
    master = subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, start_new_session=True)
    server = None
    try:
        time.sleep(1.0)
        server = subprocess.Popen([sys.executable, "-m", "rats_msgs.echo_server"], env=env,
                                  start_new_session=True)
        out = subprocess.run([sys.executable, "-m", "rats_msgs.echo_server", "--client",
                              '{"hello": "RATS"}'], env=env, capture_output=True, text=True, timeout=30)
        print(out.stdout.strip() or out.stderr.strip())
        layout = subprocess.run(["rosmsg", "show", "brics_actuator/JointPositions"], env=env,
                                capture_output=True, text=True, timeout=30)
        print("[demo] rosmsg show brics_actuator/JointPositions:\n" + layout.stdout.rstrip())
        ok = out.returncode == 0 and layout.returncode == 0
        print("[demo] result: %s" % ("foundation OK" if ok else "FAILED"))
        return 0 if ok else 1
    finally:
        for p in (server, master):
            if p is not None and p.poll() is None:
                p.terminate()
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()


if __name__ == "__main__":
    sys.exit(main())
