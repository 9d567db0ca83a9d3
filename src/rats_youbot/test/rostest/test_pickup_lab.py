#!/usr/bin/env python3
"""rostest: Rose's pickup and place through RATS against lab_sim (ground truth asserts only)."""
import math
import sys
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PoseStamped
from lab_sim.srv import PlaceObject
from lab_sim.testing import Latest
from ros_helpers.processes import wait_until
from lab_sim.world import load_config
from rats import RatsError
from rats.ros_io.client import RatsClient
from rats.ros_io.memory_client import CoreMemory
from rats_msgs.error_codes import ErrorCode
from rats_youbot.testing import registered_members, remove_test_memory

import rats_ik

OBJ = (1.2, 1.19, 0.3)          # map: in front of Rose's start pose, in the Eye's view and the arm's reach
TARGET = (1.24, 1.12, 0.8)      # where place puts it (map x, y, yaw)


class PickupLab(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_pickup_lab")
        cls.client = RatsClient(connect_timeout=30.0)
        cls.truth = Latest("/lab_sim/ground_truth/object", PoseStamped)
        want = {"hawk", "eye", "rose", "signal_light"}
        assert wait_until(lambda: want <= cls._members(), 90.0), "members not registered"
        cls.memory = CoreMemory(timeout=10.0)
        obj = load_config()["object"]
        cls.memory.set("objects/eraser/color", {"hsv_min": obj["hsv_min"], "hsv_max": obj["hsv_max"]})
        cls.memory.set("objects/eraser/size", [float(v) for v in obj["size"]])

    @classmethod
    def _members(cls):
        return registered_members(cls.client)

    @classmethod
    def tearDownClass(cls):
        remove_test_memory("/tmp/rats_pickup_lab")

    def place_truth(self, x, y, yaw):
        rospy.wait_for_service("/lab_sim/place_object", timeout=60.0)
        self.assertTrue(rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)(x, y, yaw).success)
        rospy.sleep(0.5)

    def rose_q(self):
        from sensor_msgs.msg import JointState
        m = rospy.wait_for_message("/rose/arm_1/joint_states", JointState, timeout=10.0)
        d = dict(zip(m.name, m.position))
        return np.array([d["arm_joint_%d" % i] for i in range(1, 6)])

    def test_1_pickup_from_the_spot_hawk_found_then_place(self):
        self.place_truth(*OBJ)
        found = self.client.call("hawk", "find_obj", {"object": "objects/eraser"}, timeout=90.0)
        print("hawk: %s" % found["position"], file=sys.stderr)
        res = self.client.call("rose", "pickup", {"object": "objects/eraser"}, timeout=240.0)
        print("pickup: %s" % res, file=sys.stderr)
        self.assertTrue(wait_until(lambda: self.truth.get().pose.position.z > 0.3, 10.0), self.truth.get().pose.position)
        self.assertEqual(self.memory.get("objects/eraser/held_by"), "rose")
        res = self.client.call("rose", "place", {"x": TARGET[0], "y": TARGET[1], "yaw": TARGET[2], "frame": "map"},
                               timeout=240.0)
        print("place: %s" % res, file=sys.stderr)
        self.assertTrue(wait_until(lambda: self.truth.get().pose.position.z < 0.02, 10.0))
        rospy.sleep(0.5)
        p = self.truth.get().pose.position
        err = math.hypot(p.x - TARGET[0], p.y - TARGET[1])
        print("placed %.4f m from the target" % err, file=sys.stderr)
        self.assertLess(err, 0.01)
        self.assertLess(np.abs(self.rose_q() - rats_ik.CANDLE).max(), 0.02)

    def test_2_not_where_memory_says_is_pickup_failed_in_candle(self):
        self.place_truth(3.6, 3.0, 0.0)                     # far from where the memory says
        self.memory.set("objects/eraser/position", {"frame": "map", "xyz": [1.2, 1.2, 0.006], "yaw": 0.0,
                                                     "stamp": 0.0, "source": "hawk"})
        with self.assertRaises(RatsError) as e:
            self.client.call("rose", "pickup", {"object": "objects/eraser"}, timeout=280.0)
        print("pickup: %s %s" % (e.exception.message, e.exception.params), file=sys.stderr)
        self.assertEqual(e.exception.code, ErrorCode.PICKUP_FAILED)
        self.assertLessEqual((e.exception.params or {}).get("attempts", 99), 10)
        self.assertLess(np.abs(self.rose_q() - rats_ik.CANDLE).max(), 0.02)


if __name__ == "__main__":
    rostest.rosrun("rats_youbot", "pickup_lab", PickupLab)
