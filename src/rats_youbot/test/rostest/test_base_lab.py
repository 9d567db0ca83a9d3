#!/usr/bin/env python3
"""rostest: Rose's base (move_base, loc, base_guard) against lab_sim, noise on or off.

Ground truth (/lab_sim/ground_truth/rose) is read here only to assert; raw odometry is
/rose/odom put into the map at the start pose (where lab_sim's odometry starts)."""
import json
import math
import os
import signal
import threading
import time
import unittest
import xmlrpc.client

import rosgraph
import rospy
import rostest
from geometry_msgs.msg import Twist

from lab_sim.testing import LabClient, Latest
from ros_helpers.processes import wait_until
from rats import RatsError
from rats.protocol import encode
from rats.ros_io.client import RatsClient
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode
from rats_youbot.localization import compose, wrap
from rats_youbot.testing import remove_test_memory

START = (1.6, 1.2, math.pi)      # lab.yaml robots.rose.base
MOVE_TIMEOUT = 120.0             # s wall per move_base (slack for a loaded machine)


def yaw_of(q):
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class BaseLab(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_base_lab")
        cls.noise = bool(rospy.get_param("~noise", False))
        cls.client = RatsClient(connect_timeout=30.0)
        cls.rose = LabClient("rose")
        cls.cmd_vel = Latest("/rose/cmd_vel", Twist, keep_all=True)
        assert wait_until(lambda: cls.rose.odom.msg is not None and cls.rose.truth.msg is not None, 60.0), \
            "no odometry / ground truth from lab_sim"
        assert wait_until(cls._rose_ready, 60.0), "rose does not answer loc"

    @classmethod
    def _rose_ready(cls):
        try:
            cls.client.call("rose", "loc", {}, timeout=5.0)
            return True
        except RatsError:
            return False

    @classmethod
    def tearDownClass(cls):
        remove_test_memory("/tmp/rats_youbot_base")

    # -- helpers -------------------------------------------------------------------------------
    def truth(self):
        m = self.rose.truth.get()
        return m.pose.position.x, m.pose.position.y, yaw_of(m.pose.orientation)

    def raw_odometry(self):
        m = self.rose.odom.get()
        return compose(START, (m.pose.pose.position.x, m.pose.pose.position.y, yaw_of(m.pose.pose.orientation)))

    def still(self):
        t = self.rose.odom.get().twist.twist
        return max(abs(t.linear.x), abs(t.linear.y), abs(t.angular.z)) < 1e-6

    def move_and_check(self, x, y, what):
        fb = []
        res = self.client.call("rose", "move_base", {"x": x, "y": y}, timeout=MOVE_TIMEOUT,
                               feedback_cb=lambda env: fb.append(env["params"]))
        self.assertTrue(wait_until(self.still, 10.0), "the base still moves after move_base")
        wait_until(lambda: False, 0.3)                  # ground truth and odom of the stopped base
        tx, ty, tyaw = self.truth()
        loc = self.client.call("rose", "loc", {}, timeout=10.0)
        ox, oy, _ = self.raw_odometry()
        err_target = math.hypot(tx - x, ty - y)
        err_loc = math.hypot(loc["x"] - tx, loc["y"] - ty)
        err_odom = math.hypot(ox - tx, oy - ty)
        print("%s (noise %s): truth (%.4f, %.4f) is %.4f m from the target; loc (%.4f, %.4f) %.4f m from the "
              "truth; raw odometry (%.4f, %.4f) %.4f m from the truth; result %s"
              % (what, self.noise, tx, ty, err_target, loc["x"], loc["y"], err_loc, ox, oy, err_odom, res))
        self.assertLessEqual(err_target, 0.02, res)
        self.assertLessEqual(err_loc, 0.02, loc)
        self.assertEqual(loc["frame"], "map")
        self.assertLessEqual(abs(wrap(loc["yaw"] - tyaw)), math.radians(1.0))
        self.assertGreaterEqual(res["moves"], 1)
        self.assertEqual(len(res["odom_error"]), 2)
        self.assertTrue(fb and any(f.get("progress", 0) < 1.0 for f in fb), "no progress feedback while driving")
        return err_target, err_loc, err_odom

    # -- tests ---------------------------------------------------------------------------------
    def test_1_loc_at_start(self):
        """Rose is put down by hand (lab_sim's placement error, issue 17): her first answer may be
        the nominal start with its prior covariance; once the laser has fixed her (the covariance
        below the prior's), she is within 2 cm of the truth - bounded by 20 s wall."""
        first = self.client.call("rose", "loc", {}, timeout=10.0)
        prior = first["covariance"][0][0]
        box = {"loc": first}

        def fixed():
            box["loc"] = self.client.call("rose", "loc", {}, timeout=10.0)
            return box["loc"]["covariance"][0][0] < prior or not self.noise
        self.assertTrue(wait_until(fixed, 20.0, period=0.2), box["loc"])
        loc = box["loc"]
        tx, ty, tyaw = self.truth()
        self.assertLessEqual(math.hypot(loc["x"] - tx, loc["y"] - ty), 0.02, loc)
        self.assertEqual(loc["source"], "fused")
        self.assertEqual(len(loc["covariance"]), 3)

    def test_2_long_y_move(self):
        _, err_loc, err_odom = self.move_and_check(1.6, 2.4, "long y move 1.2 m")
        if self.noise:
            self.assertGreater(err_odom, max(err_loc, 0.02), "raw odometry should be off by more than loc")

    def test_3_next_to_the_window_recess(self):
        # in front of the recess x 1..2: the laser sees the recess back 15 cm behind the wall face
        _, err_loc, err_odom = self.move_and_check(1.45, 0.42, "next to the window recess")
        if self.noise:
            self.assertGreater(err_odom, max(err_loc, 0.02), "raw odometry should be off by more than loc")

    def test_4_bad_targets_nothing_moves(self):
        before, n_cmd = self.truth(), len(self.cmd_vel.all)
        for params, codes in (({"x": 6.0, "y": 1.0}, {ErrorCode.UNREACHABLE}),       # outside the room
                              ({"x": 2.0, "y": 3.4}, {ErrorCode.UNREACHABLE}),       # into the table
                              ({"x": 0.1, "y": 1.0}, {ErrorCode.UNREACHABLE}),       # footprint in the wall
                              ({"x": "1.0", "y": 1.0}, {ErrorCode.SCHEMA}),
                              ({"x": 1.0}, {ErrorCode.MISSING_PARAM})):
            with self.assertRaises(RatsError) as e:
                self.client.call("rose", "move_base", params, timeout=30.0)
            self.assertIn(e.exception.code, codes, (params, e.exception))
        # NaN cannot be written in strict JSON: a goal with it is refused as such
        text = encode(make_envelope("rose", "move_base", {"x": 1.0, "y": 1.0})).replace('"x":1.0', '"x":NaN')
        _, result = self.client.send_text("rose", text, timeout=30.0)
        self.assertIn(json.loads(result)["header"]["error_code"], (ErrorCode.INVALID_JSON, ErrorCode.SCHEMA), result)
        wait_until(lambda: False, 0.5)
        after = self.truth()
        self.assertEqual(len(self.cmd_vel.all), n_cmd, "a bad target sent velocity commands")
        self.assertLess(math.hypot(after[0] - before[0], after[1] - before[1]), 1e-4)

    def test_5_cancel_stops_the_base(self):
        cancel = threading.Event()
        out = {}

        def run():
            try:
                out["res"] = self.client.call("rose", "move_base", {"x": 1.6, "y": 1.6}, timeout=MOVE_TIMEOUT,
                                              cancel_event=cancel)
            except RatsError as e:
                out["err"] = e

        th = threading.Thread(target=run, daemon=True)
        th.start()
        self.assertTrue(wait_until(lambda: not self.still(), 60.0), "the base never started")
        cancel.set()
        th.join(30.0)
        self.assertIn("err", out, out)
        self.assertEqual(out["err"].code, ErrorCode.ABORTED_BY_CORE)
        self.assertTrue(wait_until(self.still, 2.0), "the canceled base still moves")

    def test_9_base_guard_stops_a_killed_member(self):
        """Last: rose is SIGKILLed mid-drive; base_guard sends zero velocity within 2 s."""
        def run():
            try:
                self.client.call("rose", "move_base", {"x": 1.6, "y": 2.6}, timeout=60.0)
            except RatsError:
                pass

        threading.Thread(target=run, daemon=True).start()
        self.assertTrue(wait_until(lambda: not self.still(), 60.0), "the base never started")
        wait_until(lambda: False, 0.5)
        self.assertFalse(self.still())
        master = rosgraph.Master("/test_base_lab")
        pid = xmlrpc.client.ServerProxy(master.lookupNode("/rose")).getPid("/test_base_lab")[2]
        n_cmd = len(self.cmd_vel.all)
        os.kill(int(pid), signal.SIGKILL)
        t_kill = time.monotonic()
        self.assertTrue(wait_until(self.still, 5.0), "the base kept driving after the member was killed")
        stopped_after = time.monotonic() - t_kill
        print("base_guard: base still %.2f s (wall) after SIGKILL of rose (pid %s)" % (stopped_after, pid))
        self.assertLessEqual(stopped_after, 2.0)
        zeros = [m for m in self.cmd_vel.all[n_cmd:] if m.linear.x == 0 and m.linear.y == 0 and m.angular.z == 0]
        self.assertTrue(zeros, "no zero velocity on /rose/cmd_vel")


if __name__ == "__main__":
    rostest.rosrun("rats_youbot", "base_lab", BaseLab)
