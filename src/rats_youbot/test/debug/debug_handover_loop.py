#!/usr/bin/env python3
"""Debugging aid (issue 10): many handovers Rose -> Dummy in a row (no retry), each from a fresh
pick, to count and record the receiver's misses; run with handover_recorder.py beside it
(debug_handover_loop.test). Env: LOOP_N (cycles per variant, 3), LOOP_VARIANTS (give,take,rendezvous),
LOOP_SEED (0), LOOP_JITTER (1: random object yaw and handover spot)."""
import math
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "rostest"))
import test_handover_lab as H   # noqa: E402
from rats import RatsError       # noqa: E402


class Loop(H.HandoverLab):
    test_1_give = test_2_take = test_3_rendezvous = None      # only the loop
    test_4_receiver_that_misses_fails_class_3_giver_never_opens = None

    def test_loop(self):
        n = int(os.environ.get("LOOP_N", "3"))
        variants = os.environ.get("LOOP_VARIANTS", "give,take,rendezvous").split(",")
        rng = np.random.default_rng(int(os.environ.get("LOOP_SEED", "0")))
        jitter = os.environ.get("LOOP_JITTER", "1") == "1"
        results = []
        for i in range(n):
            for v in variants:
                yaw = float(rng.uniform(-0.8, 0.8)) if jitter else 0.3
                dxy = rng.uniform(-0.05, 0.05, 2) if jitter else np.zeros(2)
                H.OBJ = (1.21, 1.18, yaw)
                xy = (H.HANDOVER_ARM_XY[0] + dxy[0], H.HANDOVER_ARM_XY[1] + dxy[1])
                t0 = time.monotonic()
                self.drive_rose_arm_to(H.START_ARM_XY, v_max=0.3, accel=0.3, check_object=False)
                try:
                    self.pick_up_with_rose()
                    self.drive_rose_arm_to(xy)
                    log = self.run_handover("rose", "dummy", v)
                    self.settle(1.0)
                    try:
                        self.assert_holds("dummy")
                        res = "ok"
                    except AssertionError as e:
                        res = "notheld: %s" % e
                except (RatsError, AssertionError) as e:
                    res = "FAIL: %s" % e
                rospy.logwarn("LOOP %d %s yaw=%.2f xy=%s -> %s (%.0f s)", i, v, yaw, np.round(xy, 3), res,
                              time.monotonic() - t0)
                results.append((i, v, yaw, res))
                for r in ("dummy", "rose"):
                    try:
                        self.client.call(r, "gripper_open", {}, timeout=30.0)
                        self.client.call(r, "candle", {}, timeout=60.0)
                    except RatsError as e:
                        rospy.logwarn("cleanup %s: %s", r, e)
        for r in results:
            rospy.logwarn("LOOP RESULT %s", r)
        print("LOOP SUMMARY %d/%d ok" % (sum(r[3] == "ok" for r in results), len(results)), flush=True)


if __name__ == "__main__":
    rostest.rosrun("rats_youbot", "debug_handover_loop", Loop, sys.argv)
