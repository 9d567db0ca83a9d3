#!/usr/bin/env python3
"""rostest: the arm and gripper driver topics of both robots, sent as real brics messages by plain
publishers; the driver's rules as upstream (SPEC §10) and the fault injection service."""
import json
import math
import time
import unittest

import rospy
import rosservice
import rostest
from brics_actuator.msg import JointPositions, JointValue
from rosgraph_msgs.msg import Log
from std_srvs.srv import Empty

from lab_sim.srv import InjectFault
from lab_sim.testing import ARM_JOINTS, FINGERS, LabClient, Latest, SimClock, call_empty
from ros_helpers.processes import wait_until
from youbot_lab_description.urdf import load_geometry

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
        call_empty(robot, name)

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

    def reports_after(self, c, n0, count=1, timeout=5):
        self.assertTrue(wait_until(lambda: len(c.rejected.all) >= n0 + count, timeout), "no report on lab_sim/rejected")
        return [json.loads(m.data) for m in c.rejected.all[n0:]]

    def publish(self, c, entries):
        c.arm_pub.publish(JointPositions(positions=[JointValue(joint_uri=n, unit=u, value=v) for n, u, v in entries]))

    def test_3_out_of_limit_refuses_that_joint_the_others_apply(self):
        c = self.c["rose"]
        self.assertTrue(c.move_arm(CANDLE))
        n0 = len(c.rejected.all)
        target = CANDLE["arm_joint_1"] - 0.3
        c.arm({"arm_joint_1": target, "arm_joint_2": 3.0})          # j2 beyond 2.618
        report = self.reports_after(c, n0)[0]
        self.assertEqual((report["refused"], report["reason"], report["joint"]), (True, "limit", "arm_joint_2"))
        self.assertEqual(report["topic"], "arm_1/arm_controller/position_command")
        self.assertTrue(wait_until(lambda: abs(c.joints()["arm_joint_1"] - target) < 0.01, 10), c.joints())
        self.assertAlmostEqual(c.joints()["arm_joint_2"], CANDLE["arm_joint_2"], delta=0.01)

    def test_3b_limits_are_strict_from_the_encoder_ticks(self):
        c = self.c["dummy"]
        self.assertTrue(c.move_arm(CANDLE))
        n0 = len(c.rejected.all)
        # the rounded fold value of j1 (0.0100692 < 0.010069207 rad) is refused; j3's applies
        c.arm({"arm_joint_1": 0.0100692, "arm_joint_3": CANDLE["arm_joint_3"] + 0.3})
        report = self.reports_after(c, n0)[0]
        self.assertEqual((report["reason"], report["joint"]), ("limit", "arm_joint_1"))
        self.assertTrue(wait_until(lambda: abs(c.joints()["arm_joint_3"] - CANDLE["arm_joint_3"] - 0.3) < 0.01, 10))
        self.assertAlmostEqual(c.joints()["arm_joint_1"], CANDLE["arm_joint_1"], delta=0.01)
        self.assertTrue(c.move_arm(dict(zip(ARM_JOINTS, GEO["fold"])), 20))   # RATS' fold lies inside

    def test_4_wrong_unit_dropped_nothing_moves(self):
        c = self.c["dummy"]
        self.assertTrue(c.move_arm(CANDLE))
        self.clock.sleep(0.3)
        before = c.joints()
        n0 = len(c.rejected.all)
        c.arm({"arm_joint_1": 1.0, "arm_joint_2": 1.0}, unit="deg")
        reports = self.reports_after(c, n0, 2)
        self.assertEqual(sorted((r["refused"], r["reason"], r["joint"]) for r in reports),
                         [(False, "unit", "arm_joint_1"), (False, "unit", "arm_joint_2")])
        self.clock.sleep(1.0)
        after = c.joints()
        for n in ARM_JOINTS:
            self.assertAlmostEqual(after[n], before[n], delta=0.005, msg=n)

    def test_5_wrong_unit_entry_dropped_others_applied(self):
        c = self.c["dummy"]
        self.assertTrue(c.move_arm(CANDLE))
        self.publish(c, [("arm_joint_1", "deg", 1.0), ("arm_joint_2", "rad", CANDLE["arm_joint_2"] + 0.3)])
        self.assertTrue(wait_until(lambda: abs(c.joints()["arm_joint_2"] - CANDLE["arm_joint_2"] - 0.3) < 0.01, 10))
        self.assertAlmostEqual(c.joints()["arm_joint_1"], CANDLE["arm_joint_1"], delta=0.01)

    def test_5b_unknown_ignored_duplicate_keeps_first_empty_warns(self):
        c = self.c["rose"]
        self.assertTrue(c.move_arm(CANDLE))
        n0 = len(c.rejected.all)
        first, second = CANDLE["arm_joint_4"] - 0.3, CANDLE["arm_joint_4"] + 0.3
        self.publish(c, [("arm_joint_9", "rad", 1.0), ("arm_joint_4", "rad", first), ("arm_joint_4", "rad", second)])
        reports = self.reports_after(c, n0, 2)
        self.assertEqual(sorted((r["reason"], r["joint"]) for r in reports),
                         [("duplicate", "arm_joint_4"), ("unknown_joint", "arm_joint_9")])
        self.assertTrue(wait_until(lambda: abs(c.joints()["arm_joint_4"] - first) < 0.01, 10), c.joints())
        self.clock.sleep(0.5)
        self.assertAlmostEqual(c.joints()["arm_joint_4"], first, delta=0.01)
        n1 = len(c.rejected.all)
        self.publish(c, [])
        report = self.reports_after(c, n1)[0]
        self.assertEqual((report["reason"], report["joint"], report["refused"]), ("empty", None, False))

    def test_5c_refusals_are_logged_throttled(self):
        """A client re-publishing a bad command at 20 Hz: every one reported on lab_sim/rejected,
        at most a couple of lines on rosout."""
        c = self.c["dummy"]
        lines = Latest("/rosout", Log, keep_all=True)
        self.assertTrue(wait_until(lambda: lines.sub.get_num_connections() > 0, 10))
        n0 = len(c.rejected.all)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 3.0:
            c.arm({"arm_joint_2": 3.5})
            time.sleep(0.05)
        self.assertTrue(wait_until(lambda: len(c.rejected.all) - n0 >= 40, 10), len(c.rejected.all) - n0)
        time.sleep(1.0)          # let rosout deliver
        ours = [m for m in lines.all if m.name == "/lab_sim" and "arm_joint_2" in m.msg and "3.5" in m.msg]
        rospy.loginfo("20 Hz for 3 s: %d reports, %d rosout lines", len(c.rejected.all) - n0, len(ours))
        self.assertGreaterEqual(len(ours), 1)
        self.assertLessEqual(len(ours), 2)
        self.assertTrue(all(m.level == Log.WARN for m in ours))
        lines.sub.unregister()

    def test_6_motors_off_arm_sags_and_on_holds(self):
        c = self.c["dummy"]
        bent = dict(CANDLE, arm_joint_2=CANDLE["arm_joint_2"] + 0.6)
        self.assertTrue(c.move_arm(bent))
        self.clock.sleep(0.5)
        held = c.joints()
        self.srv("dummy", "arm_1/switchOffMotors")
        # switch on once it has sagged, before a joint falls onto its stop: switchOnMotors with a
        # joint on its limit fails as upstream's does (driver_extras.test)
        sag = lambda: max(abs(c.joints()[n] - held[n]) for n in ARM_JOINTS)   # noqa: E731
        self.assertTrue(wait_until(lambda: sag() > 0.1, 10.0, period=0.005), sag())
        self.srv("dummy", "arm_1/switchOnMotors")
        self.clock.sleep(0.3)
        q = c.joints()
        self.clock.sleep(1.0)
        self.assertLess(max(abs(c.joints()[n] - q[n]) for n in ARM_JOINTS), 0.05)
        self.srv("dummy", "reconnect")
        self.assertTrue(c.move_arm(CANDLE))
        # as on the robot: after switchOffMotors the next position command drives the joints again
        self.assertTrue(c.move_arm(bent))
        self.srv("dummy", "arm_1/switchOffMotors")
        self.clock.sleep(1.0)
        self.assertGreater(max(abs(c.joints()[n] - bent[n]) for n in ARM_JOINTS), 0.1)
        self.assertTrue(c.move_arm(CANDLE, 20), c.joints())
        self.clock.sleep(1.0)
        self.assertTrue(c.reached(CANDLE, 0.01), c.joints())        # and holds there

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
        c.gripper(0.02, 0.006)      # left beyond 0.0115: refused; the right finger's value applies
        report = self.reports_after(c, n0)[0]
        self.assertEqual((report["reason"], report["joint"]), ("limit", "gripper_finger_joint_l"))
        self.assertTrue(wait_until(lambda: abs(c.joints()[FINGERS[1]] - 0.006) < 5e-4, 10), c.joints())
        self.assertLess(abs(c.joints()[FINGERS[0]]), 5e-4)
        c.gripper(0.0)
        self.assertTrue(wait_until(lambda: all(abs(c.joints()[f]) < 5e-4 for f in FINGERS), 10))

    def fault(self, robot, fault, joint=""):
        rospy.wait_for_service("/lab_sim/inject_fault", 10)
        return rospy.ServiceProxy("/lab_sim/inject_fault", InjectFault)(robot, fault, joint)

    def test_9_fault_injection_stuck_joint_and_dead_driver(self):
        c = self.c["dummy"]
        self.assertTrue(c.move_arm(CANDLE))
        self.assertFalse(self.fault("dummy", "stuck_joint", "arm_joint_9").success)
        self.assertFalse(self.fault("nobody", "clear").success)
        self.assertTrue(self.fault("dummy", "stuck_joint", "arm_joint_2").success)
        try:
            bent = dict(CANDLE, arm_joint_2=CANDLE["arm_joint_2"] + 0.5, arm_joint_3=CANDLE["arm_joint_3"] + 0.5)
            c.arm(bent)
            self.assertTrue(wait_until(lambda: abs(c.joints()["arm_joint_3"] - bent["arm_joint_3"]) < 0.01, 10))
            self.clock.sleep(0.5)
            self.assertAlmostEqual(c.joints()["arm_joint_2"], CANDLE["arm_joint_2"], delta=0.01)   # stuck
        finally:
            self.assertTrue(self.fault("dummy", "clear").success)
        self.assertTrue(c.move_arm(bent), c.joints())                      # follows again
        # a dead driver: no joint states, commands and services ignored, until cleared
        self.assertTrue(self.fault("dummy", "dead_driver").success)
        try:
            self.clock.sleep(0.3)
            stamp = c.js.get().header.stamp
            c.arm(CANDLE)
            self.clock.sleep(1.0)
            self.assertEqual(c.js.get().header.stamp, stamp, "a dead driver published joint states")
            with self.assertRaises(rospy.ServiceException):
                rospy.ServiceProxy("/dummy/arm_1/switchOnMotors", Empty)()
            self.assertTrue(self.c["rose"].js.get().header.stamp > stamp)      # the other robot lives on
        finally:
            self.assertTrue(self.fault("dummy", "clear").success)
        self.assertTrue(wait_until(lambda: c.js.get().header.stamp > stamp, 10))
        self.assertTrue(c.reached(bent, 0.02), c.joints())                 # the command sent while dead was lost
        self.assertTrue(c.move_arm(CANDLE))


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "lab_sim_arm", Arm)
