#!/usr/bin/env python3
"""rostest: Rose's base via cmd_vel. ~noise false: odometry within 1 mm of ground truth, stops at
the wall with a report; ~noise true: the true travel inside the band of the model (start-up, x 3-8 % short, y gain)."""
import json
import math
import unittest

import rospy
import rosservice
import rostest
from sensor_msgs.msg import JointState
from std_srvs.srv import Empty

from lab_sim.base import expected_band
from lab_sim.srv import Reset
from lab_sim.testing import LabClient, SimClock
from ros_helpers.processes import wait_until
from lab_sim.world import load_config

CFG = load_config()


def yaw_of(q):
    return 2.0 * math.atan2(q.z, q.w)


class Base(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_lab_sim_base")
        cls.noise = rospy.get_param("~noise", False)
        cls.clock = SimClock()
        assert wait_until(lambda: rosservice.get_service_type("/lab_sim/reset") is not None, 60), "no lab_sim"
        cls.rose = LabClient("rose")
        assert cls.rose.connected(30)
        cls.reset = rospy.ServiceProxy("/lab_sim/reset", Reset)

    def setUp(self):
        self.assertTrue(self.reset(4).success)
        self.clock.sleep(0.2)

    def truth(self):
        p = self.rose.truth.get().pose
        return p.position.x, p.position.y, yaw_of(p.orientation)

    def odom(self):
        p = self.rose.odom.get().pose.pose
        return p.position.x, p.position.y, yaw_of(p.orientation)

    def drive(self, vx, vy, wz, seconds):
        self.rose.drive(vx, vy, wz)
        self.assertTrue(self.clock.sleep(seconds))
        self.rose.drive(0.0, 0.0, 0.0)
        self.clock.sleep(0.2)

    def still(self, timeout=10.0):
        """Wait (wall-bounded) until odometry reports zero twist and the truth stopped changing."""
        def stopped():
            t = self.rose.odom.get().twist.twist
            a = self.truth()
            self.clock.sleep(0.1)
            b = self.truth()
            return (abs(t.linear.x) + abs(t.linear.y) + abs(t.angular.z) < 1e-9
                    and max(abs(u - v) for u, v in zip(a, b)) < 1e-6)
        return wait_until(stopped, timeout)

    def in_start_frame(self, start, pose):
        """pose (map) in the base frame at `start` (map)."""
        dx, dy = pose[0] - start[0], pose[1] - start[1]
        c, s = math.cos(start[2]), math.sin(start[2])
        return c * dx + s * dy, -s * dx + c * dy, math.atan2(math.sin(pose[2] - start[2]), math.cos(pose[2] - start[2]))

    def test_odom_message_and_wheels(self):
        m = self.rose.odom.get()
        self.assertEqual(m.header.frame_id, "rose/odom")
        self.assertEqual(m.child_frame_id, "rose/base_footprint")
        self.rose.drive(0.1, 0.0, 0.0)
        wheels = rospy.wait_for_message("/rose/base/joint_states", JointState, 5)
        self.assertEqual(len(wheels.name), 8)     # 4 wheels + 4 virtual casters, as the real driver
        ok = wait_until(lambda: abs(self.rose.odom.msg.twist.twist.linear.x - 0.1) < 1e-9, 5)
        self.rose.drive(0.0, 0.0, 0.0)
        self.assertTrue(ok)

    def test_exact_odom_within_1mm(self):
        if self.noise:
            self.skipTest("noise on")
        # both read at standstill, and odometry as a delta from its own start (a reset's zero and
        # a last moving sample can land late on a loaded machine)
        self.assertTrue(self.still())
        start, odo0 = self.truth(), self.odom()
        for twist, secs in (((0.2, 0.0, 0.0), 1.5), ((0.0, -0.25, 0.0), 1.2), ((0.1, 0.1, 0.4), 1.0)):
            self.drive(*twist, secs)
        self.assertTrue(self.still())
        odo, true = self.in_start_frame(odo0, self.odom()), self.in_start_frame(start, self.truth())
        self.assertGreater(math.hypot(odo[0], odo[1]), 0.4)
        self.assertLess(math.hypot(odo[0] - true[0], odo[1] - true[1]), 1e-3, (odo, true))
        self.assertLess(abs(odo[2] - true[2]), 1e-3)

    def test_stops_at_wall_and_reports(self):
        if self.noise:
            self.skipTest("noise on")
        n0 = len(self.rose.contact.all)
        self.rose.drive(0.4, 0.0, 0.0)        # facing the east wall (x = 0) from x = 1.6
        self.assertTrue(wait_until(lambda: len(self.rose.contact.all) > n0, 30), "no contact report")
        self.clock.sleep(0.5)
        x, y, _ = self.truth()
        self.assertAlmostEqual(x, 0.295, delta=0.02)      # chassis front (0.295 m) at the wall
        self.assertIn("walls", self.rose.contact.all[-1].data)
        self.clock.sleep(0.5)
        self.assertAlmostEqual(self.truth()[0], x, delta=1e-6)   # stays stopped
        self.rose.drive(0.0, 0.0, 0.0)

    def test_bad_twist_refused_node_keeps_running(self):
        n0 = len(self.rose.rejected.all)
        start = self.truth()
        self.rose.drive(float("nan"), 0.0, 0.0)
        self.assertTrue(wait_until(lambda: len(self.rose.rejected.all) > n0, 5), "no report on rejected")
        self.assertIn("non-finite", json.loads(self.rose.rejected.all[-1].data)["message"])
        self.clock.sleep(0.3)
        self.assertAlmostEqual(self.truth()[0], start[0], delta=1e-6)
        self.drive(0.2, 0.0, 0.0, 0.5)                    # still alive and obeying
        self.assertLess(self.truth()[0], start[0] - 0.05)

    def test_base_motors_off_stops_and_next_cmd_vel_drives_again(self):
        # as upstream: switchOffMotors sets the wheel currents to 0 (the base stops) and the next
        # cmd_vel (setBaseVelocity) drives the wheels again; there is no cmd_vel timeout
        self.rose.drive(0.2, 0.0, 0.0)
        self.assertTrue(wait_until(lambda: abs(self.odom()[0]) > 0.02, 10))
        rospy.ServiceProxy("/rose/base/switchOffMotors", Empty)()
        self.clock.sleep(0.3)
        stopped = self.truth()
        self.clock.sleep(0.5)
        self.assertAlmostEqual(self.truth()[0], stopped[0], delta=1e-6)
        self.drive(0.2, 0.0, 0.0, 1.0)      # 1 s: the noisy base starts late and accelerates
        self.assertLess(self.truth()[0], stopped[0] - 0.05)
        rospy.ServiceProxy("/rose/base/switchOnMotors", Empty)()

    def test_noise_x_short_and_y_in_band(self):
        """The true travel lies inside the band the model gives for the commanded one (its own
        start-up, x shortfall, y gain and stop slide); odometry is ahead on x, behind on y."""
        if not self.noise:
            self.skipTest("noise off")
        cfg = CFG["noise"]["base"]
        start = self.truth()
        self.drive(0.2, 0.0, 0.0, 3.0)
        odo, true = self.odom(), self.in_start_frame(start, self.truth())
        lo, hi = expected_band(cfg, [((0.2, 0.0, 0.0), odo[0] / 0.2)], 0, dt=0.004)
        self.assertTrue(lo - 0.003 <= true[0] <= hi + 0.003, (odo, true, lo, hi))
        self.assertLess(true[0], odo[0] - 0.02)             # start-up + 3-8 %: centimetres short
        self.assertLessEqual(abs(math.degrees(true[2])), cfg["yaw_per_m_deg"] * abs(true[0]) + 0.01)
        # y: a long move (1.2 m at 0.25 m/s) along base -y (= map +y for yaw pi, into the room)
        self.assertTrue(self.reset(9).success)
        self.clock.sleep(0.2)
        start = self.truth()
        n0 = len(self.rose.contact.all)
        self.drive(0.0, -0.25, 0.0, 4.8)
        self.assertEqual(len(self.rose.contact.all), n0)    # free path, no wall contact
        odo, true = self.odom(), self.in_start_frame(start, self.truth())
        lo, hi = expected_band(cfg, [((0.0, -0.25, 0.0), abs(odo[1]) / 0.25)], 1, dt=0.004)
        lo, hi = -hi, -lo                                   # travel along -y: the band mirrored
        self.assertTrue(lo - 0.005 <= -true[1] <= hi + 0.005, (true, odo, lo, hi))
        self.assertGreater(abs(true[1]) - abs(odo[1]), 0.1)  # odometry more than 10 cm behind
        err = abs(true[1] - odo[1])
        rospy.loginfo("noise: odometry y %.3f m, true %.3f m, error %.1f cm (band %.3f..%.3f m)",
                      odo[1], true[1], 100 * err, lo, hi)


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "lab_sim_base", Base)
