#!/usr/bin/env python3
"""rostest: Rose picks the eraser up from the floor with plain brics commands (waypoints from a
straight-down closed form), the object rises with the gripper; opening drops it; a grasp
beside the object closes on nothing."""
import math
import unittest

import numpy as np
import rospy
import rosservice
import rostest

from lab_sim import scripted
from youbot_lab_description import urdf
from lab_sim.srv import PlaceObject, Reset
from lab_sim.testing import rose_arm_base_from_truth, ARM_JOINTS, FINGERS, LabClient, Latest, SimClock
from ros_helpers.processes import wait_until
from geometry_msgs.msg import PoseStamped

GEO = urdf.load_geometry()
CANDLE = dict(zip(ARM_JOINTS, GEO["candle"]))
OBJ = (1.21, 1.18, 0.3)
GRASP_Z = 0.003   # tool point (fingertip ends) 3 mm above the floor


class Grasp(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_lab_sim_grasp")
        cls.clock = SimClock()
        assert wait_until(lambda: rosservice.get_service_type("/lab_sim/reset") is not None, 60), "no lab_sim"
        cls.rose = LabClient("rose")
        assert cls.rose.connected(30)
        cls.obj = Latest("/lab_sim/ground_truth/object", PoseStamped)
        cls.place = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)
        cls.reset = rospy.ServiceProxy("/lab_sim/reset", Reset)

    def arm_base(self):
        return rose_arm_base_from_truth(self.rose.truth.get().pose)

    def at(self, x, y, yaw, z):
        q = scripted.down_ik(GEO, scripted.to_frame(self.arm_base(), [x, y, z]), yaw=yaw - math.pi)
        self.assertIsNotNone(q)
        return q

    def open_close(self, value):
        self.rose.gripper(value)
        self.clock.sleep(0.8)

    def pick(self, x, y, yaw):
        r = self.rose
        self.assertTrue(r.move_arm(CANDLE, 20))
        self.open_close(0.0115)
        self.assertTrue(r.move_arm(self.at(x, y, yaw, 0.06), 20))
        for z in np.linspace(0.06, GRASP_Z, 12):          # approach along the gripper z axis
            r.move_arm(self.at(x, y, yaw, z), 5, tol=0.02)
        self.assertTrue(r.move_arm(self.at(x, y, yaw, GRASP_Z), 10))
        self.open_close(0.0)
        for z in np.linspace(GRASP_Z, 0.15, 15):
            r.move_arm(self.at(x, y, yaw, z), 5, tol=0.02)
        self.assertTrue(r.move_arm(self.at(x, y, yaw, 0.15), 10))
        self.clock.sleep(0.5)

    def z_obj(self):
        return self.obj.get().pose.position.z

    def test_1_pick_lifts_and_open_drops(self):
        self.assertTrue(self.reset(1).success)
        self.assertTrue(self.place(*OBJ).success)
        self.clock.sleep(0.3)
        self.pick(*OBJ)
        self.assertGreater(self.z_obj(), 0.12)             # lifted with the gripper
        fingers = [self.rose.joints()[f] for f in FINGERS]
        self.assertTrue(all(0.006 < f < 0.0125 for f in fingers), fingers)   # stopped on the object
        self.assertTrue(self.rose.move_arm(CANDLE, 20))    # carried to candle
        self.assertGreater(self.z_obj(), 0.6)
        self.assertTrue(self.rose.move_arm(self.at(OBJ[0], OBJ[1], OBJ[2], 0.15), 20))
        self.open_close(0.0115)                            # open above the floor: it drops
        self.assertTrue(wait_until(lambda: self.z_obj() < 0.02, 10), self.z_obj())

    def test_2_missed_grasp_closes_on_nothing(self):
        self.assertTrue(self.reset(1).success)
        self.assertTrue(self.place(OBJ[0] + 0.07, OBJ[1], OBJ[2]).success)
        self.clock.sleep(0.3)
        self.pick(*OBJ)
        self.assertLess(self.z_obj(), 0.02)
        self.assertTrue(all(self.rose.joints()[f] < 0.001 for f in FINGERS))


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "lab_sim_grasp", Grasp)
