#!/usr/bin/env python3
"""rostest: lab.launch as a whole + the tidy-up scenario driver."""
import unittest

import rospy
import rostest

from rats_lab import scenario
from rats_lab.node import run_from_params


class LabSmoke(unittest.TestCase):
    def test_scenario_steps_that_exist_succeed(self):
        rospy.init_node("test_lab_smoke")
        report = run_from_params()
        print(scenario.format_report(report))
        rows = {r["step"].split()[0]: r for r in report["steps"]}
        self.assertTrue(rows["1"]["ok"])
        hawk = rows["2"]
        self.assertIsNotNone(hawk["position"], hawk["detail"])
        self.assertEqual(hawk["position"]["frame"], "map")
        self.assertLessEqual(hawk["error_m"], scenario.HAWK_GOAL_M, hawk["detail"])
        eye = rows["3"]
        self.assertIsNotNone(eye["position"], eye["detail"])
        self.assertEqual(eye["position"]["frame"], "rose/arm_link_0")
        self.assertLessEqual(eye["error_m"], scenario.EYE_GOAL_M, eye["detail"])
        self.assertTrue(report["ok"])


if __name__ == "__main__":
    rostest.rosrun("rats_lab", "test_lab_smoke", LabSmoke)
