#!/usr/bin/env python3
"""rostest: the handover between Rose and Dummy in lab_sim (noise off), through rats_core."""
import json
import math
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
import tf2_ros
from brics_actuator.msg import JointPositions
from geometry_msgs.msg import PoseStamped, TransformStamped

import rats_ik
from lab_sim.srv import PlaceObject
from lab_sim.testing import LabClient, Latest
from ros_helpers.processes import wait_until
from lab_sim.world import load_config
from rats import RatsError
from rats_msgs.error_codes import ErrorCode
from rats_msgs.srv import MemoryDelete, MemoryGet, MemorySet
from rats_youbot.testing import connect_arm_lab, remove_test_memory
from test_youbot_lab import YoubotLab

OBJ = (1.21, 1.18, 0.3)     # map x, y, yaw: in front of Rose's start pose (rats_youbot's pick test)
GRASP_Z = 0.003             # tool point 3 mm above the floor: the fingers cover 9 of the 12 mm, as pickup's grasp_depth 0.75
HANDOVER_ARM_XY = (2.0, 2.75)   # Rose's arm base for the handover: 0.70 m in front of Dummy's
START_ARM_XY = (1.457, 1.2)     # Rose's arm base at her start pose (lab.yaml), where she picks


def task(giver, receiver, variant):
    return "steps:\n  - handover: {giver: %s, receiver: %s, variant: %s}\n" % (giver, receiver, variant)


class HandoverLab(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.client, cls.lab = connect_arm_lab("test_handover_lab", LabClient)
        cls.obj = Latest("/lab_sim/ground_truth/object", PoseStamped)
        # map -> rose/odom: exact without noise (odometry starts at Rose's start pose); a test
        # fixture standing in for Rose's localization, published only if nobody else does
        buf = tf2_ros.Buffer()
        cls._listener = tf2_ros.TransformListener(buf)
        try:
            buf.lookup_transform("map", "rose/odom", rospy.Time(0), rospy.Duration(3.0))
        except tf2_ros.TransformException:
            b = load_config()["robots"]["rose"]["base"]
            t = TransformStamped()
            t.header.stamp, t.header.frame_id, t.child_frame_id = rospy.Time.now(), "map", "rose/odom"
            t.transform.translation.x, t.transform.translation.y = b["xyz"][0], b["xyz"][1]
            t.transform.rotation.z, t.transform.rotation.w = math.sin(b["yaw"] / 2), math.cos(b["yaw"] / 2)
            cls._static = tf2_ros.StaticTransformBroadcaster()
            cls._static.sendTransform(t)

    # the arm members' rostest's helpers: members registered, joints and fingers, sim-time wait,
    # rose/arm_link_0 in map from ground truth
    _members = YoubotLab.__dict__["_members"]
    q = YoubotLab.q
    settle = YoubotLab.settle
    rose_arm_base = YoubotLab.rose_arm_base

    @classmethod
    def tearDownClass(cls):
        remove_test_memory("/tmp/rats_handover_lab")

    # -- helpers -------------------------------------------------------------------------------
    def pick_up_with_rose(self):
        place = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)
        self.assertTrue(place(*OBJ).success)
        self.settle(0.5)
        grasp = np.linalg.inv(self.rose_arm_base()) @ rats_ik.pose(OBJ[0], OBJ[1], GRASP_Z, 0.0, math.pi, OBJ[2])
        above = grasp.copy()
        above[:3, 3] -= 0.04 * grasp[:3, 2]
        c = self.client
        c.call("rose", "candle", {}, timeout=60.0)
        c.call("rose", "gripper_open", {}, timeout=30.0)
        c.call("rose", "move_to_pose", {"pose": above.tolist(), "symmetric_gripper": True}, timeout=60.0)
        c.call("rose", "approach", {"distance": 0.04}, timeout=60.0)
        self.assertTrue(c.call("rose", "gripper_close", {}, timeout=30.0)["holding"])
        c.call("rose", "candle", {}, timeout=60.0)
        self.assertTrue(wait_until(lambda: self.obj.get().pose.position.z > 0.6, 10.0))
        # what the pickup action writes (the tidy-up declares the object's size from lab.yaml): the
        # handover's receiver aims into the free part of the eraser and checks its grasp on it
        self._memory_set("objects/eraser", {"size": load_config()["object"]["size"], "held_by": "rose"})
        self._memory_set("handover/grasp/rose", 0.0)

    def drive_rose_arm_to(self, xy, tol=0.01, timeout=120.0, v_max=0.1, accel=0.1, check_object=True):
        """cmd_vel closed on ground truth (test set-up; RATS itself never reads it), speed and
        acceleration limited as move_base's while holding (base.BASE_DEFAULTS holding_v_max,
        holding_accel) so that the held object stays between the fingers."""
        rose = self.lab["rose"]
        ok, v, period = False, np.zeros(2), 0.05
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            T = self.rose_arm_base()
            e = np.array(xy) - T[:2, 3]
            if np.linalg.norm(e) < tol and np.linalg.norm(v) < 0.02:
                ok = True
                break
            yaw = math.atan2(T[1, 0], T[0, 0])
            c, s = math.cos(yaw), math.sin(yaw)
            want = np.array([c * e[0] + s * e[1], -s * e[0] + c * e[1]])     # in Rose's base frame
            n = np.linalg.norm(want)
            speed = min(v_max, math.sqrt(2 * accel * 0.8 * n), 1.5 * n)
            want = want / n * speed if n > 1e-9 else want
            dv = want - v
            if np.linalg.norm(dv) > accel * period:
                dv = dv / np.linalg.norm(dv) * accel * period
            v = v + dv
            rose.drive(float(v[0]), float(v[1]), 0.0)
            time.sleep(period)
        for _ in range(5):
            rose.drive(0.0, 0.0, 0.0)
            time.sleep(period)
        self.assertTrue(ok, "Rose did not reach %s (at %s)" % (xy, self.rose_arm_base()[:2, 3]))
        self.settle(0.5)
        if check_object:
            self.assertGreater(self.obj.get().pose.position.z, 0.6, "Rose lost the object while driving")
            self.assertGreater(self.q("rose")[1].sum(), 0.002, "the object slipped out of Rose's fingers")

    def dummy_tool_in_map(self):
        t = load_config()["robots"]["dummy"]["arm_base"]
        B = rats_ik.pose(*t["xyz"], 0.0, 0.0, t["yaw"])
        return (B @ rats_ik.fk(self.q("dummy")[0]))[:3, 3]

    def rose_tool_in_map(self):
        return (self.rose_arm_base() @ rats_ik.fk(self.q("rose")[0]))[:3, 3]

    def run_handover(self, giver, receiver, variant):
        res = self.client.call("rats_core", "run_task", {"task": task(giver, receiver, variant)}, timeout=240.0)
        log = res["handovers"][-1]
        rospy.loginfo("handover %s %s -> %s: k=%s j=%s t=%.1f s iota=%s m parts=%s", variant, giver, receiver,
                      log["k"], log["j"], log["t"], log["iota"], log["t_parts"])
        return log

    def assert_holds(self, robot):
        """Ground truth: the object sits between that robot's fingertips (within 3 cm) and is off the table."""
        tool = self.dummy_tool_in_map() if robot == "dummy" else self.rose_tool_in_map()
        p = self.obj.get().pose.position
        d = np.linalg.norm(np.array([p.x, p.y, p.z]) - tool)
        self.assertLess(d, 0.03, "object %.3f m from %s's tool point" % (d, robot))
        self.assertGreater(p.z, 0.5)

    def assert_candle(self, robot):
        self.assertLessEqual(np.abs(self.q(robot)[0] - rats_ik.CANDLE).max(), 0.02, robot)

    def fetch_and_hand_over(self, variant):
        """Rose fetches the object from the floor near her start pose and hands it to Dummy."""
        self.drive_rose_arm_to(START_ARM_XY, v_max=0.3, accel=0.3, check_object=False)
        self.pick_up_with_rose()
        self.drive_rose_arm_to(HANDOVER_ARM_XY)
        log = self.run_handover("rose", "dummy", variant)
        self.assertEqual(log["k"], {"give": 4, "take": 5, "rendezvous": 5}[variant])
        self.assertEqual(log["j"], 1)
        self.assertLess(log["iota"], 0.01)
        self.assertEqual(log["grasp"]["rule"], "aimed")
        self.assertEqual(log["grasp"]["attempts"][-1]["check"], "ok", log["grasp"])
        self.assertEqual(self._memory_get("objects/eraser/held_by"), "dummy")
        self.settle(1.0)
        self.assert_holds("dummy")
        self.assert_candle("dummy")
        self.assert_candle("rose")
        self.assertLess(self.q("rose")[1].sum(), 0.023 + 1e-3)
        return log

    def let_dummy_drop_it(self):
        self.client.call("dummy", "gripper_open", {}, timeout=30.0)

    # -- tests ---------------------------------------------------------------------------------
    # give (k 4) is not repeated here: tests/robustness re-triggers the tidy-up's give three times in
    # make test with noise on (ground truth: the object on Dummy's table within 2 cm, k 4, iota < 1 cm),
    # test_multihost runs it across hosts, and test/unit/test_handover.py checks its order of actions,
    # both arms in candle at the end and its log; take and rendezvous below keep the lab's j 1
    def test_2_take(self):
        self.fetch_and_hand_over("take")
        n = max(self._memory_get("handover/log"), key=int)
        self.assertEqual(self._memory_get("handover/log/%s" % n)["k"], 5)     # the log the core keeps in memory
        self.let_dummy_drop_it()

    def test_3_rendezvous(self):
        self.fetch_and_hand_over("rendezvous")     # Dummy keeps it for test 4

    def test_4_receiver_that_misses_fails_class_3_giver_never_opens(self):
        # Dummy still holds the object (test 3); Rose as the receiver is configured to stop 3 cm
        # short of Dummy's fingertips (handover/config insertion -0.03), so she closes on nothing
        # twice (the regrasp re-aims along the object, not deeper) while the giver genuinely holds it. (An object that vanishes from the giver's gripper is
        # no longer a miss: the giver's fingers close past it and it no longer counts as holding.)
        self.assert_holds("dummy")
        self._memory_set("handover/config", {"insertion": -0.03})
        grip = Latest("/dummy/arm_1/gripper_controller/position_command", JointPositions, keep_all=True)
        self.settle(0.5)
        try:
            with self.assertRaises(RatsError) as e:
                self.run_handover("dummy", "rose", "give")
        finally:
            self._memory_delete("handover/config")
        self.assertEqual(e.exception.code, ErrorCode.HANDOVER_FAILED, e.exception)
        self.assertIn("closed on nothing", e.exception.message)
        opened = [v.value for m in grip.all for v in m.positions if v.value > 0.005]
        self.assertEqual(opened, [], "Dummy's gripper was told to open")
        log = self._memory_get("handover/log")
        log = log[max(log, key=int)]
        self.assertEqual(log["error_code"], int(ErrorCode.HANDOVER_FAILED))
        # the receiver tried once more, re-aimed, before the handover failed - the giver holding all along
        self.assertEqual([a["check"] for a in log["grasp"]["attempts"]], ["nothing", "nothing"], log["grasp"])
        self.settle(1.0)
        self.assert_candle("dummy")
        self.assert_candle("rose")
        self.assert_holds("dummy")                 # the giver kept it

    def _memory_delete(self, path):
        rospy.wait_for_service("/rats_core/memory/delete", timeout=10.0)
        r = rospy.ServiceProxy("/rats_core/memory/delete", MemoryDelete)(path=path)
        self.assertEqual(r.error_code, 0, r.error_message)

    def _memory_set(self, path, value):
        rospy.wait_for_service("/rats_core/memory/set", timeout=10.0)
        r = rospy.ServiceProxy("/rats_core/memory/set", MemorySet)(path=path, json=json.dumps(value))
        self.assertEqual(r.error_code, 0, r.error_message)

    def _memory_get(self, path):
        rospy.wait_for_service("/rats_core/memory/get", timeout=10.0)
        r = rospy.ServiceProxy("/rats_core/memory/get", MemoryGet)(path=path)
        self.assertEqual(r.error_code, 0, r.error_message)
        return json.loads(r.json)


if __name__ == "__main__":
    rostest.rosrun("rats_youbot", "handover_lab", HandoverLab, sys.argv)
