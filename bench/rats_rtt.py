#!/usr/bin/env python3
"""RATS goal round trip: the RATS client (rats.ros_io.client.RatsClient) vs a stock
actionlib.SimpleActionClient.send_goal_and_wait, against the same member (a toy member's
``echo`` action served by rats' ActionServer runtime), N goals each, sequential.

Reported: p50 / p95 / p99 / max in ms and the ratio stock / RATS; plus both clients against
the same member started with actionlib's default status_list_timeout (5 s) instead of the
members' 0.5 s (every goal transition republishes the whole status array, which grows with
the goals of the last status_list_timeout seconds). Goal: RATS p95 <= 10 ms
(the issue measured the stock client at 4 ms median, 105 ms p95 on this machine).
The script starts its own master on a free loopback port, the member, and ends both (by PID).

Run: make bench   (or: source devel/setup.bash; .venv/bin/python bench/rats_rtt.py [--n 1000])
"""
import argparse
import os
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))
from ros_helpers.processes import free_port, stop_group as stop  # noqa: E402
from _results import Emitter, sized  # noqa: E402

GOAL_P95_MS = 10.0


def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q / 100.0 * (len(xs) - 1))))]


def row(name, ts):
    ms = [t * 1e3 for t in ts]
    print("%-49s %8.2f %8.2f %8.2f %8.2f" % (name, pct(ms, 50), pct(ms, 95), pct(ms, 99), max(ms)), flush=True)
    return pct(ms, 50), pct(ms, 95)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=sized(1000, 100))
    args = ap.parse_args()
    port = free_port()
    home = tempfile.mkdtemp(prefix="rats_rtt_")
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1",
               ROS_HOSTNAME="127.0.0.1", ROS_HOME=home)
    os.environ.update(env)
    procs = []
    log = open(os.path.join(home, "bench.log"), "w")
    try:
        procs.append(subprocess.Popen(["rosmaster", "--core", "-p", str(port)], env=env, stdout=log, stderr=log,
                                      start_new_session=True))
        import rosgraph
        deadline = time.monotonic() + 20
        while not rosgraph.is_master_online():
            if time.monotonic() > deadline:
                raise SystemExit("no master on port %d within 20 s" % port)
            time.sleep(0.1)
        procs.append(subprocess.Popen(["rosrun", "rats", "toy_member", "__name:=bench", "_inactivity_timeout:=0"],
                                      env=env, stdout=log, stderr=log, start_new_session=True))
        # the same member with actionlib's default status_list_timeout (5 s) for comparison
        subprocess.run(["rosparam", "set", "/bench_default/rats/status_list_timeout", "5.0"], env=env, check=True,
                       stdout=log, stderr=log, timeout=30)
        procs.append(subprocess.Popen(["rosrun", "rats", "toy_member", "__name:=bench_default", "_inactivity_timeout:=0"],
                                      env=env, stdout=log, stderr=log, start_new_session=True))
        import actionlib
        import rospy
        from rats_msgs.msg import RatsAction, RatsGoal
        from rats.protocol import encode
        from rats.ros_io.client import RatsClient
        from rats_msgs.envelope import make_envelope
        rospy.init_node("rats_rtt_bench", disable_signals=True)
        client = RatsClient(connect_timeout=30.0)
        params = {"object": "eraser", "xyz": [1.0, 2.0, 0.006]}

        def rats_run(member):
            client.call(member, "echo", {"warm": True}, timeout=30)
            for _ in range(20):
                client.call(member, "echo", params, timeout=10)
            ts = []
            for i in range(args.n):
                t0 = time.perf_counter()
                r = client.call(member, "echo", params, timeout=10)
                ts.append(time.perf_counter() - t0)
                assert r == params
            return ts

        def stock_run(member):
            stock = actionlib.SimpleActionClient("/%s/rats" % member, RatsAction)
            if not stock.wait_for_server(rospy.Duration(30)):
                raise SystemExit("stock client: no server at /%s/rats" % member)
            for _ in range(20):
                stock.send_goal_and_wait(RatsGoal(json=encode(make_envelope(member, "echo", params))), rospy.Duration(10))
            ts = []
            for i in range(args.n):
                text = encode(make_envelope(member, "echo", params, goal_id="s%d" % i))
                t0 = time.perf_counter()
                stock.send_goal_and_wait(RatsGoal(json=text), rospy.Duration(10))
                ts.append(time.perf_counter() - t0)
                assert stock.get_result() is not None
            return ts

        print("round trip over %d goals (ms)                        p50      p95      p99      max" % args.n)
        r50, r95 = row("RATS client -> member", rats_run("bench"))
        s50, s95 = row("stock SimpleActionClient -> member", stock_run("bench"))
        row("RATS client -> member, actionlib status 5 s", rats_run("bench_default"))
        d50, d95 = row("stock client -> member, actionlib status 5 s", stock_run("bench_default"))
        print("ratio stock/RATS, same server: p50 %.1fx, p95 %.1fx; vs stock on actionlib defaults: p50 %.1fx, p95 %.1fx"
              % (s50 / r50, s95 / r95, d50 / r50, d95 / r95))
        ok = r95 <= GOAL_P95_MS
        out = Emitter("rats_rtt", goals=args.n)
        out("RATS client round trip p50", r50, "ms", peer="stock SimpleActionClient, same server", peer_value=s50,
            ratio=s50 / r50, ratio_of="peer / ours")
        out("RATS client round trip p95", r95, "ms", peer="stock SimpleActionClient, same server", peer_value=s95,
            ratio=s95 / r95, ratio_of="peer / ours", goal="<= %.0f ms" % GOAL_P95_MS, met=ok)
        out("RATS client round trip p95 vs stock on actionlib defaults", r95, "ms",
            peer="stock client, actionlib status_list_timeout 5 s", peer_value=d95, ratio=d95 / r95,
            ratio_of="peer / ours")
        print("goal RATS p95 <= %.0f ms: %s (%.2f ms)" % (GOAL_P95_MS, "met" if ok else "MISSED", r95), flush=True)
        rospy.signal_shutdown("bench done")
        return 0 if ok else 1
    finally:
        for p in reversed(procs):
            stop(p)
        log.close()


if __name__ == "__main__":
    sys.exit(main())
