#!/usr/bin/env python3
"""rostest: lab.launch as a whole - every member registers with the core and the Hawk finds the
object within 5 cm of the truth (the whole tidy-up is tidy_up.test)."""
import unittest

import rospy
import rostest

from rats.ros_io.client import RatsClient
from rats.ros_io.memory_client import CoreMemory
from rats_lab import scenario
from rats_lab.ros_io import GroundTruth, lab_config


class LabSmoke(unittest.TestCase):
    def test_members_register_and_hawk_finds_the_object(self):
        rospy.init_node("test_lab_smoke")
        client = RatsClient(connect_timeout=30.0)
        registry = scenario.wait_for_members(client, scenario.MEMBERS, 120.0)
        self.assertTrue(set(scenario.MEMBERS) <= set(registry))
        cfg = lab_config()
        name, data = scenario.object_data(cfg)
        memory = CoreMemory(timeout=10.0)
        memory.set("objects/%s/color" % name, data["color"])
        memory.set("objects/%s/size" % name, data["size"])
        truth = GroundTruth(data["size"][2])
        res = client.call("hawk", "find_obj", {"object": "objects/%s" % name}, timeout=90.0)
        self.assertEqual(res["position"]["frame"], "map")
        deadline = rospy.Time.now() + rospy.Duration(10.0)
        while truth.object_xy() is None and rospy.Time.now() < deadline and not rospy.is_shutdown():
            rospy.sleep(0.1)
        self.assertIsNotNone(truth.object_xy(), "no ground truth of the object")
        err = scenario.planar_error(res["position"]["xyz"], truth.object_xy())
        print("hawk: %s, %.1f cm from the truth" % (res["position"]["xyz"], 100 * err))
        self.assertLessEqual(err, scenario.HAWK_GOAL_M)


if __name__ == "__main__":
    rostest.rosrun("rats_lab", "test_lab_smoke", LabSmoke)
