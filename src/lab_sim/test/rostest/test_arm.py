#!/usr/bin/env python3
"""rostest: the arm and gripper driver topics of both robots, sent by plain publishers."""
import json
import math
import unittest

import rospy
import rosservice
import rostest
from std_srvs.srv import Empty

from lab_sim.testing import ARM_JOINTS, FINGERS, LabClient, SimClock, wait_until
from lab_sim.urdf import load_geometry

GEO = load_geometry()
CANDLE = dict(zip(ARM_JOINTS, GEO["candle"]))


class Arm(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_lab_sim_arm")
        cls.clock = SimClock()
        assert wait_until(lambda: rosservice.get_service_type("/lab_sim/reset") is not None, 60), "no lab_sim"
        cls.c = {r: LabClient(r) for r in ("dummy", "rose")}
        for c in cls.c.values():
            assert c.connected(30)

    def srv(self, robot, name):
        rospy.wait_for_service("/%s/%s" % (robot, name), 10)
        rospy.ServiceProxy("/%s/%s" % (robot, name), Empty)()

    def test_1_candle_converges_in_both_namespaces(self):
        for robot in ("dummy", "rose"):
            c = self.c[robot]
            start = c.joints()
            t0 = self.clock.now()
            c.arm(CANDLE)
            # smooth: after 0.5 s sim time joint 1 has moved, but at most pi/2 rad/s * 0.5 s
            self.clock.sleep(0.5)
            d1 = abs(c.joints()["arm_joint_1"] - start["arm_joint_1"])
            self.assertGreater(d1, 0.2)
            self.assertLess(d1, math.pi / 2 * (self.clock.now() - t0) + 0.05)
            # the arm watcher's criteria (SPEC §10): every joint within 0.01 rad, sum of squares < 1e-4
            sq = lambda: sum((c.joints()[n] - v) ** 2 for n, v in CANDLE.items())  # noqa: E731
            self.assertTrue(wait_until(lambda: c.reached(CANDLE, 0.01) and sq() < 1e-4, 20),
                            "%s: %s" % (robot, c.joints()))
            # both topics carry the same state
            arm_js = rospy.wait_for_message("/%s/arm_1/joint_states" % robot, type(c.js.msg), 5)
            self.assertEqual(list(arm_js.name), ARM_JOINTS + FINGERS)

    def test_2_partial_command_moves_one_joint(self):
        c = self.c["dummy"]
        self.assertTrue(c.move_arm(CANDLE))
        target = {"arm_joint_3": CANDLE["arm_joint_3"] + 0.4}
        self.assertTrue(c.move_arm(target))
        j = c.joints()
        for n in ("arm_joint_1", "arm_joint_2", "arm_joint_5"):
            self.assertAlmostEqual(j[n], CANDLE[n], delta=0.02)

    def check_rejected(self, robot, cmd, unit, expect_refused):
        c = self.c[robot]
        self.assertTrue(c.move_arm(CANDLE))
        self.clock.sleep(0.3)
        before = c.joints()
        n0 = len(c.rejected.all)
        c.arm(cmd, unit=unit)
        self.assertTrue(wait_until(lambda: len(c.rejected.all) > n0, 5), "no report on lab_sim/rejected")
        report = json.loads(c.rejected.all[-1].data)
        self.assertEqual(report["refused"], expect_refused)
        self.assertEqual(report["topic"], "arm_1/arm_controller/position_command")
        self.clock.sleep(1.0)
        after = c.joints()
        for n in ARM_JOINTS:
            self.assertAlmostEqual(after[n], before[n], delta=0.005, msg=n)

    def test_3_out_of_limit_refused_nothing_moves(self):
        # one legal and one illegal value: the whole command is refused
        self.check_rejected("rose", {"arm_joint_1": 1.0, "arm_joint_2": 3.0}, "rad", True)

    def test_4_wrong_unit_dropped_nothing_moves(self):
        self.check_rejected("dummy", {"arm_joint_1": 1.0, "arm_joint_2": 1.0}, "deg", False)

    def test_5_wrong_unit_entry_dropped_others_applied(self):
        c = self.c["dummy"]
        self.assertTrue(c.move_arm(CANDLE))
        from brics_actuator.msg import JointPositions, JointValue
        c.arm_pub.publish(JointPositions(positions=[
            JointValue(joint_uri="arm_joint_1", unit="deg", value=1.0),
            JointValue(joint_uri="arm_joint_2", unit="rad", value=CANDLE["arm_joint_2"] + 0.3)]))
        self.assertTrue(wait_until(lambda: abs(c.joints()["arm_joint_2"] - CANDLE["arm_joint_2"] - 0.3) < 0.01, 10))
        self.assertAlmostEqual(c.joints()["arm_joint_1"], CANDLE["arm_joint_1"], delta=0.01)

    def test_6_motors_off_arm_sags_and_on_holds(self):
        c = self.c["dummy"]
        bent = dict(CANDLE, arm_joint_2=CANDLE["arm_joint_2"] + 0.6)
        self.assertTrue(c.move_arm(bent))
        self.clock.sleep(0.5)
        held = c.joints()
        self.srv("dummy", "arm_1/switchOffMotors")
        self.clock.sleep(1.5)
        sag = max(abs(c.joints()[n] - held[n]) for n in ARM_JOINTS)
        self.assertGreater(sag, 0.1)
        self.srv("dummy", "arm_1/switchOnMotors")
        self.clock.sleep(0.3)
        q = c.joints()
        self.clock.sleep(1.0)
        self.assertLess(max(abs(c.joints()[n] - q[n]) for n in ARM_JOINTS), 0.05)
        self.srv("dummy", "reconnect")
        self.assertTrue(c.move_arm(CANDLE))

    def test_7_velocity_command(self):
        c = self.c["rose"]
        self.assertTrue(c.move_arm(CANDLE))
        # the position command travels on another connection: let it land before the velocity one
        self.clock.sleep(0.3)
        start = c.joints()["arm_joint_1"]
        c.arm_velocity({"arm_joint_1": -0.5})
        # the rate between two joint_states 0.5 s (their sim stamps) apart once the joint moves:
        # the displacement over a fixed window also counted how late (in sim time, at
        # real_time_factor 2 on a loaded machine) the start and stop commands landed
        self.assertTrue(wait_until(lambda: c.joints()["arm_joint_1"] < start - 0.02, 10), "no motion")
        m0 = c.js.get()
        self.clock.sleep(0.5)
        m1 = c.js.get()
        c.arm_velocity({"arm_joint_1": 0.0})
        i = m0.name.index("arm_joint_1")
        rate = (m1.position[i] - m0.position[i]) / (m1.header.stamp - m0.header.stamp).to_sec()
        rospy.loginfo("arm_joint_1 rate under -0.5 rad/s velocity command: %.4f rad/s", rate)
        self.assertAlmostEqual(rate, -0.5, delta=0.05)
        self.clock.sleep(0.2)

    def test_8_gripper_opens_and_closes(self):
        c = self.c["rose"]
        c.gripper(0.0115)
        self.assertTrue(wait_until(lambda: all(abs(c.joints()[f] - 0.0115) < 5e-4 for f in FINGERS), 10))
        c.gripper(0.0)
        self.assertTrue(wait_until(lambda: all(abs(c.joints()[f]) < 5e-4 for f in FINGERS), 10))
        n0 = len(c.rejected.all)
        c.gripper(0.02)      # beyond 0.0115: refused
        self.assertTrue(wait_until(lambda: len(c.rejected.all) > n0, 5))
        self.clock.sleep(0.5)
        self.assertTrue(all(abs(c.joints()[f]) < 5e-4 for f in FINGERS))


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "lab_sim_arm", Arm)
