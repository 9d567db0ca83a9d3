#!/usr/bin/env python3
"""rostest: the signal light against lab_sim's driver topics (SPEC §10). The test judges motion
itself from the joint states and odometry (sim-time stamps) and asserts the light's record."""
import math
import subprocess
import sys
import threading
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from ros_helpers.processes import wait_until
from rats import RatsError
from rats.ros_io.client import RatsClient
from rats_msgs.error_codes import ErrorCode
from rats_youbot.testing import registered_members, remove_test_memory

JOINT_STEP = 0.0004      # rad between two 50 Hz readings (0.02 rad/s): the test's "moving"
BASE_SPEED = 0.001       # m/s in odometry
BLINK, STILL = 5.0, 2.0  # s sim time (the light's defaults)
STAMP_SLACK = 0.1        # s: a state is stamped when the test receives it (later than sent)


class Recorder:
    def __init__(self):
        self.lock = threading.Lock()
        self.states = []     # (sim t, state) at receipt
        self.motion = []     # (sim t, source)
        self.prev = {}
        rospy.Subscriber("/signal_light/state", String, self._on_state, queue_size=50)
        for r in ("dummy", "rose"):
            rospy.Subscriber("/%s/arm_1/joint_states" % r, JointState, self._on_js, callback_args=r, queue_size=50)
        rospy.Subscriber("/rose/odom", Odometry, self._on_odom, queue_size=50)

    def _on_state(self, m):
        with self.lock:
            self.states.append((rospy.get_time(), m.data))

    def _on_js(self, m, robot):
        q = np.array(m.position, float)
        prev = self.prev.get(robot)
        self.prev[robot] = q
        if prev is not None and prev.shape == q.shape and np.abs(q - prev).max() > JOINT_STEP:
            with self.lock:
                self.motion.append((m.header.stamp.to_sec(), robot))

    def _on_odom(self, m):
        t = m.twist.twist
        if max(math.hypot(t.linear.x, t.linear.y), abs(t.angular.z)) > BASE_SPEED:
            with self.lock:
                self.motion.append((m.header.stamp.to_sec(), "rose/base"))

    def state(self):
        with self.lock:
            return self.states[-1][1] if self.states else None

    def snapshot(self):
        with self.lock:
            return list(self.states), list(self.motion)


def state_at(states, t):
    s = None
    for ts, v in states:
        if ts > t:
            break
        s = v
    return s


class SignalLightLab(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_signal_light")
        cls.client = RatsClient(connect_timeout=30.0)
        cls.rec = Recorder()
        cls.cmd_vel = rospy.Publisher("/rose/cmd_vel", Twist, queue_size=5)
        assert wait_until(lambda: cls._members() >= {"dummy", "rose", "signal_light"}, 90.0), "members not registered"

    @classmethod
    def _members(cls):
        return registered_members(cls.client)

    @classmethod
    def tearDownClass(cls):
        remove_test_memory("/tmp/rats_signal_light")

    def wait_green(self, timeout=60.0):
        self.assertTrue(wait_until(lambda: self.rec.state() == "green", timeout), "the light never turned green")

    def assert_never_green_while_moving(self, states, motion, t0):
        for tm, src in motion:
            if tm >= t0:
                self.assertNotEqual(state_at(states, tm - STAMP_SLACK), "green",
                                    "green at %.2f while %s moved" % (tm, src))

    def test_1_blink_before_the_first_motion_one_per_episode_green_after(self):
        self.wait_green()
        t0 = rospy.get_time()
        self.client.call("rose", "candle", {}, timeout=120.0)
        self.client.call("dummy", "candle", {}, timeout=120.0)     # the same episode: no second blink
        self.client.call("rose", "gripper_open", {}, timeout=60.0)
        self.wait_green()
        states, motion = self.rec.snapshot()
        after = [(t, s) for t, s in states if t >= t0 - STAMP_SLACK]
        yellows = [t for t, s in after if s == "yellow"]
        self.assertEqual(len(yellows), 1, "one blink per episode: %s" % after)
        moves = [m for m in motion if m[0] >= t0]
        self.assertTrue(moves, "nothing moved")
        first = moves[0][0]
        lead = first - yellows[0]
        print("yellow %.2f s before the first motion (%s); states %s" % (lead, moves[0][1], after), file=sys.stderr)
        self.assertGreaterEqual(lead, BLINK - STAMP_SLACK)
        self.assertEqual({m[1] for m in moves} >= {"rose", "dummy"}, True)
        self.assert_never_green_while_moving(states, motion, t0)
        green = [t for t, s in after if s == "green" and t > first][0]
        last = max(t for t, _ in moves if t < green)
        print("green %.2f s after the last motion" % (green - last), file=sys.stderr)
        self.assertGreaterEqual(green - last, STILL - STAMP_SLACK)
        self.assertLess(green - last, STILL + 1.5)

    def test_2_unannounced_base_motion_is_red_at_once(self):
        self.wait_green()
        t0 = rospy.get_time()
        tw = Twist()
        tw.linear.x = 0.05
        end = t0 + 1.0
        while rospy.get_time() < end and not rospy.is_shutdown():
            self.cmd_vel.publish(tw)
            rospy.sleep(0.1)
        self.cmd_vel.publish(Twist())
        self.assertTrue(wait_until(lambda: self.rec.state() == "red", 10.0))
        self.wait_green()
        states, motion = self.rec.snapshot()
        moves = [m for m in motion if m[0] >= t0 and m[1] == "rose/base"]
        self.assertTrue(moves, "the base did not move")
        reds = [t for t, s in states if t >= t0 and s == "red"]
        print("red %.3f s after the unannounced base motion began" % (reds[0] - moves[0][0]), file=sys.stderr)
        self.assertLess(reds[0] - moves[0][0], 0.5, "red late")
        # nobody announced it, so the light learns of it from the first odometry reading: from then on red
        self.assert_never_green_while_moving(states, motion, reds[0] + STAMP_SLACK)

    def test_3_without_the_light_motion_is_precondition(self):
        self.wait_green()
        nodes = subprocess.run(["rosnode", "kill", "/signal_light"], capture_output=True, timeout=30)
        self.assertEqual(nodes.returncode, 0, nodes.stderr)
        t0 = rospy.get_time()
        with self.assertRaises(RatsError) as e:
            self.client.call("dummy", "fold", {}, timeout=60.0)
        self.assertEqual(e.exception.code, ErrorCode.PRECONDITION, e.exception.message)
        _, motion = self.rec.snapshot()
        self.assertEqual([m for m in motion if m[0] >= t0 and m[1] == "dummy"], [])


if __name__ == "__main__":
    rostest.rosrun("rats_youbot", "signal_light_lab", SignalLightLab)
