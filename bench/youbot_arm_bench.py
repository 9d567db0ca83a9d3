#!/usr/bin/env python3
"""rats_youbot arm bench: Dummy's move_to_pose through the member against lab_sim (noise off).

N seeded random poses (the FK of joint vectors near candle, tool point ≥ 0.15 m above the
mounting plate, as the thesis' 25 poses of appendix B): end-effector error of the FK of the
reached joint_states vs the target (mean / max, mm and deg — thesis on hardware: mean 1.57 mm /
0.34°, max 3.78 mm / 0.66°; goal ≤ 5 mm / 1°), the action's wall time vs the ideal motion time
(largest |Δq| / (π/2 rad/s)) and vs its own cost() bid, and the re-sends.
The script starts its own master on a free loopback port (sim.launch + rats_youbot's
youbot.launch) and ends it by PID.

Run: make bench   (or: source devel/setup.bash; .venv/bin/python bench/youbot_arm_bench.py [--n 25])
"""
import argparse
import math
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "tools"))
from ros_helpers.processes import free_port, stop_group as stop  # noqa: E402
from _results import Emitter, sized  # noqa: E402

GOAL_MM, GOAL_DEG = 5.0, 1.0


def poses(n, seed):
    import rats_ik
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        q = np.clip(rats_ik.CANDLE + rng.uniform(-0.9, 0.9, 5), rats_ik.LOWER + 0.05, rats_ik.UPPER - 0.05)
        T = rats_ik.fk(q)
        if T[2, 3] >= 0.15 and rats_ik.ik_all(T):
            out.append(T)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=sized(25, 3))
    ap.add_argument("--seed", type=int, default=7)
    args = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    port = free_port()
    env = dict(os.environ, ROS_MASTER_URI="http://127.0.0.1:%d" % port, ROS_IP="127.0.0.1")
    log = tempfile.NamedTemporaryFile(prefix="youbot_arm_bench_", suffix=".log", delete=False)
    launch = subprocess.Popen(["roslaunch", "-p", str(port), os.path.join(root, "src/lab_sim/launch/sim.launch"),
                               os.path.join(root, "src/rats_youbot/launch/youbot.launch"), "noise:=false",
                               "rose:=false", "inactivity_timeout:=0"],
                              env=env, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        os.environ.update(env)
        import rospy
        import rats_ik
        from lab_sim.testing import LabClient
        from ros_helpers.processes import wait_until
        from rats.protocol import encode
        from rats.ros_io.client import RatsClient
        from rats_msgs.envelope import make_envelope
        from rats_msgs.srv import Cost
        from rats_youbot.arm import ARM_JOINTS
        rospy.init_node("youbot_arm_bench", disable_signals=True)
        lab = LabClient("dummy")
        if not wait_until(lambda: lab.js.msg is not None, 90.0):
            print("no joint states from lab_sim (log %s)" % log.name)
            return 1
        rospy.wait_for_service("/dummy/cost", timeout=60.0)
        bid = rospy.ServiceProxy("/dummy/cost", Cost)
        client = RatsClient(connect_timeout=30.0)
        client.call("dummy", "candle", {}, timeout=60.0)
        rows = []
        for i, T in enumerate(poses(args.n, args.seed)):
            params = {"pose": [float(v) for v in rats_ik.pose_to_xyzrpy(T)]}
            j = lab.joints()
            q0 = np.array([j[n] for n in ARM_JOINTS])
            cost = bid(json=encode(make_envelope("dummy", "move_to_pose", params))).cost
            t0 = time.monotonic()
            res = client.call("dummy", "move_to_pose", params, timeout=60.0)
            wall = time.monotonic() - t0
            ideal = float(np.max(np.abs(np.array(res["q"]) - q0))) / (math.pi / 2)
            s0 = rospy.get_time()
            wait_until(lambda: rospy.get_time() > s0 + 0.5, 10.0)
            j = lab.joints()
            dp, dr = rats_ik.pose_error(T, rats_ik.fk([j[n] for n in ARM_JOINTS]))
            rows.append((np.linalg.norm(dp) * 1e3, np.abs(dp).max() * 1e3, math.degrees(np.abs(dr).max()),
                         wall, ideal, cost, res["resends"]))
            print("pose %2d  xyz (%.3f %.3f %.3f)  err %.2f mm (axis max %.2f) %.3f deg  wall %.2f s  ideal %.2f s  "
                  "bid %.2f s  re-sends %d" % ((i + 1,) + tuple(T[:3, 3]) + rows[-1]), flush=True)
        a = np.array(rows)
        print()
        print("rats_youbot move_to_pose on Dummy (lab_sim, noise off), %d poses:" % len(rows))
        print("  position error (axis max) mean %.2f mm, max %.2f mm   (thesis hw: 1.57 / 3.78 mm; goal %.0f mm)"
              % (a[:, 1].mean(), a[:, 1].max(), GOAL_MM))
        print("  orientation error (axis max) mean %.3f deg, max %.3f deg   (thesis hw: 0.34 / 0.66 deg; goal %.0f deg)"
              % (a[:, 2].mean(), a[:, 2].max(), GOAL_DEG))
        print("  action wall time mean %.2f s vs ideal motion %.2f s (ratio %.2f); bid mean %.2f s (bid/wall %.2f)"
              % (a[:, 3].mean(), a[:, 4].mean(), a[:, 3].mean() / max(a[:, 4].mean(), 1e-9), a[:, 5].mean(),
                 a[:, 5].mean() / a[:, 3].mean()))
        print("  re-sends: %d in total (after a stall)" % int(a[:, 6].sum()))
        ok = a[:, 1].max() <= GOAL_MM and a[:, 2].max() <= GOAL_DEG
        print("  goal %s" % ("met" if ok else "MISSED"))
        out = Emitter("youbot_arm_bench", poses=len(rows), seed=args.seed, noise="off")
        hw = "thesis, youBot hardware (appendix B)"
        out("move_to_pose position error (axis max), mean", a[:, 1].mean(), "mm", peer=hw, peer_value=1.57,
            ratio=a[:, 1].mean() / 1.57, ratio_of="ours / thesis")
        out("move_to_pose position error (axis max), max", a[:, 1].max(), "mm", peer=hw, peer_value=3.78,
            ratio=a[:, 1].max() / 3.78, ratio_of="ours / thesis", goal="<= %.0f mm" % GOAL_MM,
            met=a[:, 1].max() <= GOAL_MM)
        out("move_to_pose orientation error (axis max), mean", a[:, 2].mean(), "deg", peer=hw, peer_value=0.34,
            ratio=a[:, 2].mean() / 0.34, ratio_of="ours / thesis")
        out("move_to_pose orientation error (axis max), max", a[:, 2].max(), "deg", peer=hw, peer_value=0.66,
            ratio=a[:, 2].max() / 0.66, ratio_of="ours / thesis", goal="<= %.0f deg" % GOAL_DEG,
            met=a[:, 2].max() <= GOAL_DEG)
        out("move_to_pose wall time, mean", a[:, 3].mean(), "s", peer="ideal motion (max |dq| / (pi/2 rad/s))",
            peer_value=a[:, 4].mean(), ratio=a[:, 3].mean() / max(a[:, 4].mean(), 1e-9), ratio_of="ours / ideal")
        out("cost() bid, mean", a[:, 5].mean(), "s", peer="action wall time", peer_value=a[:, 3].mean(),
            ratio=a[:, 5].mean() / a[:, 3].mean(), ratio_of="bid / wall")
        return 0 if ok else 1
    finally:
        stop(launch)
        log.close()


if __name__ == "__main__":
    sys.exit(main())
