#!/usr/bin/env python3
"""rostest: the dummy and rose arm members against lab_sim's driver topics (noise off)."""
import math
import sys
import time
import unittest

import numpy as np
import rospy
import rostest

import rats_ik
from brics_actuator.msg import JointPositions
from geometry_msgs.msg import PoseStamped
from lab_sim.srv import PlaceObject
from lab_sim.testing import rose_arm_base_from_truth, LabClient, Latest
from ros_helpers.processes import wait_until
from rats import RatsError
from rats_msgs.error_codes import ErrorCode
from rats_youbot.testing import connect_arm_lab, registered_members, remove_test_memory
from rats_youbot.arm import ARM_JOINTS, FINGERS

# reachable for Dummy (front, elbow up): the pose of a joint vector inside the limits, as a 6-vector
REACHABLE = [float(v) for v in rats_ik.pose_to_xyzrpy(rats_ik.fk([2.2, 1.2, -2.0, 2.6, 2.0]))]
UNREACHABLE = [1.0, 0.0, 0.1, 0.0, math.pi, 0.0]   # 1 m away: beyond a2 + a3 + tool
OBJ = (1.21, 1.18, 0.3)    # map x, y, yaw: in front of Rose's start pose (lab_sim's grasp test)
GRASP_Z = 0.003            # tool point 3 mm above the floor (the fingers cover 9 of the 12 mm)


class YoubotLab(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # joint states from lab_sim and both members registered with the core
        cls.client, cls.lab = connect_arm_lab("test_youbot_lab", LabClient)
        cls.commands = Latest("/dummy/arm_1/arm_controller/position_command", JointPositions, keep_all=True)
        # each member's own joint-state subscription connects on its own schedule (seconds under load)
        for r in ("dummy", "rose"):
            assert wait_until(lambda: cls._member_q(r) is not None, 60.0), r + " sees no joint states"

    @classmethod
    def _members(cls):
        return registered_members(cls.client)

    @classmethod
    def _member_q(cls, robot):
        try:
            return cls.client.call(robot, "arm_base", {"frame": robot + "/arm_link_0"}, timeout=5.0).get("q")
        except RatsError:
            return None

    @classmethod
    def tearDownClass(cls):
        remove_test_memory("/tmp/rats_youbot_lab")

    def q(self, robot):
        j = self.lab[robot].joints()
        return np.array([j[n] for n in ARM_JOINTS]), np.array([j[n] for n in FINGERS])

    def bid(self, member, action, params):
        from rats.protocol import encode
        from rats_msgs.envelope import make_envelope
        from rats_msgs.srv import Cost
        rospy.wait_for_service("/%s/cost" % member, timeout=10.0)
        r = rospy.ServiceProxy("/%s/cost" % member, Cost)(json=encode(make_envelope(member, action, params)))
        return r.error_code, r.error_message, r.cost

    def settle(self, seconds=0.5):
        """Let sim time pass (wall-bounded)."""
        t0 = rospy.get_time()
        wait_until(lambda: rospy.get_time() > t0 + seconds, 10.0)

    def test_1_rose_candle(self):
        fb = []
        res = self.client.call("rose", "candle", {}, timeout=60.0, feedback_cb=lambda env: fb.append(env["params"]))
        q, _ = self.q("rose")
        # progress feedback while moving (feedback travels on another topic: allow it a moment)
        wait_until(lambda: len(fb) >= 3, 5.0)
        prog = [f["progress"] for f in fb]
        self.assertGreaterEqual(len(prog), 3, fb)
        self.assertLess(prog[0], 0.5)
        self.assertEqual(len(fb[-1]["q"]), 5)
        err = np.abs(q - rats_ik.CANDLE)
        rospy.loginfo("rose candle: joint errors %s rad, %d re-sends", np.round(err, 4).tolist(), res["resends"])
        self.assertLessEqual(err.max(), 0.01)
        self.assertLessEqual(float(np.sum(err ** 2)), 1e-4)
        self.assertEqual(len(res["q"]), 5)

    def test_2_dummy_move_to_pose(self):
        target = rats_ik.pose(*REACHABLE)
        q_before, _ = self.q("dummy")
        code, msg, cost = self.bid("dummy", "move_to_pose", {"pose": REACHABLE})
        self.assertEqual(code, 0, msg)
        expected = np.abs(rats_ik.ik_nearest(target, q_before)[1] - q_before).max() / (math.pi / 2)
        self.assertGreater(cost, expected)
        self.assertLess(cost, expected + 2.0)
        self.assertLess(np.abs(self.q("dummy")[0] - q_before).max(), 1e-3, "a bid moved the arm")
        self.assertEqual(self.bid("dummy", "move_to_pose", {"pose": UNREACHABLE})[0], ErrorCode.UNREACHABLE)
        res = self.client.call("dummy", "move_to_pose", {"pose": REACHABLE}, timeout=60.0)
        self.assertFalse(res["projected"])
        self.settle()
        q, _ = self.q("dummy")
        dp, dr = rats_ik.pose_error(target, rats_ik.fk(q))
        rospy.loginfo("dummy move_to_pose: FK of joint_states vs target: %s mm, %s deg (config %s)",
                      np.round(dp * 1e3, 2).tolist(), np.round(np.degrees(dr), 3).tolist(), res["config"])
        self.assertLess(np.abs(dp).max(), 0.005)
        self.assertLess(np.degrees(np.abs(dr)).max(), 1.0)
        # 4x4 form, same pose: already there, nearly no motion
        res2 = self.client.call("dummy", "move_to_pose", {"pose": target.tolist(), "frame": "local"}, timeout=60.0)
        self.assertLess(np.abs(np.array(res2["q"]) - q).max(), 0.011)

    def test_2b_dummy_move_to_pose_in_map(self):
        """A pose given in map goes through tf (map -> dummy/arm_link_0 is static in the lab)."""
        import tf2_ros
        buf = tf2_ros.Buffer()
        tf2_ros.TransformListener(buf)
        t = buf.lookup_transform("map", "dummy/arm_link_0", rospy.Time(0), rospy.Duration(10.0))
        tr, r = t.transform.translation, t.transform.rotation
        yaw = 2 * math.atan2(r.z, r.w)        # the arm base stands upright: a yaw only
        self.assertLess(abs(r.x) + abs(r.y), 1e-6)
        T_map_arm = rats_ik.pose(tr.x, tr.y, tr.z, 0.0, 0.0, yaw)
        local = rats_ik.fk([2.6, 1.0, -1.8, 2.4, 2.5])
        res = self.client.call("dummy", "move_to_pose", {"pose": (T_map_arm @ local).tolist(), "frame": "map"},
                               timeout=60.0)
        self.settle()
        q, _ = self.q("dummy")
        dp, dr = rats_ik.pose_error(local, rats_ik.fk(q))
        rospy.loginfo("dummy move_to_pose in map: %s mm, %s deg", np.round(dp * 1e3, 2).tolist(),
                      np.round(np.degrees(dr), 3).tolist())
        self.assertLess(np.abs(dp).max(), 0.005)
        self.assertLess(np.degrees(np.abs(dr)).max(), 1.0)
        self.assertLess(np.abs(np.array(res["pose"][:3]) - local[:3, 3]).max(), 1e-4)

    def test_3_unreachable_does_not_move(self):
        q0, _ = self.q("dummy")
        n_rej = len(self.lab["dummy"].rejected.all)
        n_cmd = len(self.commands.all)
        with self.assertRaises(RatsError) as e:
            self.client.call("dummy", "move_to_pose", {"pose": UNREACHABLE}, timeout=30.0)
        self.assertEqual(e.exception.code, ErrorCode.UNREACHABLE)
        self.assertIn("unreachable", e.exception.message)
        with self.assertRaises(RatsError) as e:
            self.client.call("dummy", "move_joints", {"q": [6.5, 1.0, -1.0, 1.0, 1.0]}, timeout=30.0)
        self.assertEqual(e.exception.code, ErrorCode.UNREACHABLE)
        self.assertIn("arm_joint_1", e.exception.message)
        self.settle(1.0)
        q1, _ = self.q("dummy")
        self.assertEqual(len(self.commands.all), n_cmd, "an arm command was sent for an unreachable target")
        # (the sim's position control creeps by ~1 mrad/s after a motion; a move would be far larger)
        self.assertLess(np.abs(q1 - q0).max(), 0.005, "the arm moved after an unreachable target")
        self.assertEqual(len(self.lab["dummy"].rejected.all), n_rej, "a command reached the driver and was refused")

    def test_4_gripper_open_close(self):
        res = self.client.call("rose", "gripper_open", {}, timeout=30.0)
        _, f = self.q("rose")
        self.assertGreater(f.min(), 0.0115 - 0.001)
        self.assertFalse(res["holding"])
        res = self.client.call("rose", "gripper_close", {}, timeout=30.0)
        _, f = self.q("rose")
        self.assertLess(f.max(), 0.001)
        self.assertFalse(res["holding"], "closed on nothing, yet holding")

    def test_5_move_joints_and_approach(self):
        # Dummy straight down above the table plate, then a 4 cm approach in 8 steps of 5 mm
        start = rats_ik.pose(0.15, 0.0, 0.09, 0.0, math.pi, 0.0)
        self.client.call("dummy", "move_to_pose", {"pose": start.tolist()}, timeout=60.0)
        res = self.client.call("dummy", "approach", {}, timeout=60.0)
        self.assertEqual(res["waypoints"], 8)
        self.settle()
        q, _ = self.q("dummy")
        dp, dr = rats_ik.pose_error(rats_ik.fk(q), start)
        rospy.loginfo("dummy approach: moved %s mm", np.round(dp * 1e3, 2).tolist())
        # moved 4 cm down along the gripper z axis (= map -z here), nothing sideways
        self.assertAlmostEqual(float(-dp[2]), -0.04, delta=0.005)
        self.assertLess(abs(dp[0]) + abs(dp[1]), 0.005)

    def rose_arm_base(self):
        return rose_arm_base_from_truth(self.lab["rose"].truth.get().pose)

    def test_7_rose_picks_the_object_and_safe_state_keeps_it(self):
        obj = Latest("/lab_sim/ground_truth/object", PoseStamped)
        place = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)
        self.assertTrue(place(*OBJ).success)
        self.settle(0.5)
        # gripper straight down, fingers across the object's long axis, in rose/arm_link_0
        grasp_map = rats_ik.pose(OBJ[0], OBJ[1], GRASP_Z, 0.0, math.pi, OBJ[2])
        grasp = np.linalg.inv(self.rose_arm_base()) @ grasp_map
        above = grasp.copy()
        above[:3, 3] -= 0.04 * grasp[:3, 2]        # 4 cm back along the gripper z axis
        c = self.client
        c.call("rose", "candle", {}, timeout=60.0)
        c.call("rose", "gripper_open", {}, timeout=30.0)
        c.call("rose", "move_to_pose", {"pose": above.tolist(), "symmetric_gripper": True}, timeout=60.0)
        res = c.call("rose", "approach", {"distance": 0.04}, timeout=60.0)
        self.assertEqual(res["waypoints"], 8)
        res = c.call("rose", "gripper_close", {}, timeout=30.0)
        rospy.loginfo("rose gripper_close on the object: fingers %s m, holding %s", res["fingers"], res["holding"])
        self.assertTrue(res["holding"], res)
        self.assertGreater(res["width"], 0.010)
        c.call("rose", "candle", {}, timeout=60.0)
        self.assertTrue(wait_until(lambda: obj.get().pose.position.z > 0.6, 10.0), obj.get().pose.position.z)
        # holding: fold is refused, and the safe state is candle, still holding
        with self.assertRaises(RatsError) as e:
            c.call("rose", "fold", {}, timeout=30.0)
        self.assertEqual(e.exception.code, ErrorCode.PRECONDITION)
        c.call("rose", "safe", {}, timeout=60.0)
        q, _ = self.q("rose")
        self.assertLessEqual(np.abs(q - rats_ik.CANDLE).max(), 0.01)
        self.assertGreater(obj.get().pose.position.z, 0.6)
        # back down above the spot (in candle the open gripper would be a cup), open: it drops
        c.call("rose", "move_to_pose", {"pose": above.tolist(), "symmetric_gripper": True}, timeout=60.0)
        res = c.call("rose", "gripper_open", {}, timeout=30.0)
        self.assertFalse(res["holding"])
        self.assertTrue(wait_until(lambda: obj.get().pose.position.z < 0.03, 10.0), obj.get().pose.position.z)
        c.call("rose", "safe", {}, timeout=60.0)
        q, _ = self.q("rose")
        self.assertLessEqual(np.abs(q - rats_ik.FOLD).max(), 0.01)

    def test_8_stuck_joint_fails_clearly_then_recovers(self):
        # a joint that does not follow (injected in lab_sim, as a blocked gear on the robot): the
        # watcher re-sends, then the action fails with HARDWARE/TIMEOUT and says so
        from lab_sim.srv import InjectFault
        rospy.wait_for_service("/lab_sim/inject_fault", 10)
        fault = rospy.ServiceProxy("/lab_sim/inject_fault", InjectFault)
        self.client.call("dummy", "candle", {}, timeout=60.0)
        self.assertTrue(fault("dummy", "stuck_joint", "arm_joint_2").success)
        try:
            t0 = time.monotonic()
            with self.assertRaises(RatsError) as e:
                self.client.call("dummy", "move_joints", {"q": [2.5, 1.0, -2.0, 2.0, 2.5]}, timeout=60.0)
            rospy.loginfo("dummy with a stuck joint: %s after %.1f s", e.exception, time.monotonic() - t0)
            self.assertIn(e.exception.code, (ErrorCode.HARDWARE, ErrorCode.TIMEOUT))
            self.assertIn("re-send", e.exception.message)
        finally:
            self.assertTrue(fault("dummy", "clear", "").success)
        self.client.call("dummy", "candle", {}, timeout=60.0)
        q, _ = self.q("dummy")
        self.assertLessEqual(np.abs(q - rats_ik.CANDLE).max(), 0.01)

    def test_8b_dead_driver_is_hardware(self):
        from lab_sim.srv import InjectFault
        rospy.wait_for_service("/lab_sim/inject_fault", 10)
        fault = rospy.ServiceProxy("/lab_sim/inject_fault", InjectFault)
        self.assertTrue(fault("dummy", "dead_driver", "").success)
        try:
            with self.assertRaises(RatsError) as e:
                self.client.call("dummy", "move_joints", {"q": [2.5, 1.0, -2.0, 2.0, 2.5]}, timeout=60.0)
            rospy.loginfo("dummy with a dead driver: %s", e.exception)
            self.assertEqual(e.exception.code, ErrorCode.HARDWARE)
        finally:
            stamp = self.lab["dummy"].js.get().header.stamp
            self.assertTrue(fault("dummy", "clear", "").success)
        # the driver speaks again: once its joint states flow, the member commands again
        self.assertTrue(wait_until(lambda: self.lab["dummy"].js.get().header.stamp > stamp, 10.0))
        self.settle(0.3)
        self.client.call("dummy", "candle", {}, timeout=60.0)

    def test_9_busy_arm_and_cancel(self):
        import threading
        c = self.client
        c.call("rose", "fold", {}, timeout=60.0)
        fb, out, cancel = [], {}, threading.Event()

        def run():
            try:
                out["result"] = c.call("rose", "candle", {}, timeout=60.0, cancel_event=cancel,
                                       feedback_cb=lambda env: fb.append(env["params"]))
            except RatsError as e:
                out["error"] = e
        t = threading.Thread(target=run, daemon=True)
        t.start()
        self.assertTrue(wait_until(lambda: len(fb) >= 1, 10.0), "no feedback from the moving arm")
        # a second goal for the same arm while it moves: BUSY, and it sends nothing
        with self.assertRaises(RatsError) as e:
            c.call("rose", "fold", {}, timeout=30.0)
        self.assertEqual(e.exception.code, ErrorCode.BUSY)
        cancel.set()
        t.join(30.0)
        self.assertFalse(t.is_alive())
        self.assertIn("error", out, out)
        self.assertEqual(out["error"].code, ErrorCode.ABORTED_BY_CORE)
        q0, _ = self.q("rose")
        self.settle(1.0)
        q1, _ = self.q("rose")
        self.settle(0.5)
        q2, _ = self.q("rose")
        rospy.loginfo("rose canceled: %.3f rad from candle; moved %.3f rad after the result, then %.4f rad",
                      np.abs(q1 - rats_ik.CANDLE).max(), np.abs(q1 - q0).max(), np.abs(q2 - q1).max())
        self.assertGreater(np.abs(q1 - rats_ik.CANDLE).max(), 0.1, "the canceled motion went on to candle")
        # the hold command (the position at the cancel) lags the moving arm by a few cycles
        self.assertLess(np.abs(q1 - q0).max(), 0.4, "the arm did not stop after the cancel")
        self.assertLess(np.abs(q2 - q1).max(), 0.005, "the arm does not hold still after the cancel")
        c.call("rose", "fold", {}, timeout=60.0)

    def test_6_fold_via_move_joints(self):
        res = self.client.call("dummy", "move_joints", {"q": rats_ik.FOLD.tolist()}, timeout=60.0)
        q, _ = self.q("dummy")
        self.assertLessEqual(np.abs(q - rats_ik.FOLD).max(), 0.01)
        self.assertEqual(len(res["q"]), 5)


if __name__ == "__main__":
    rostest.rosrun("rats_youbot", "youbot_lab", YoubotLab, sys.argv)
