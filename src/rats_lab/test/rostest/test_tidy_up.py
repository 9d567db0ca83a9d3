#!/usr/bin/env python3
"""rostest: the tidy-up end to end through the scenario driver (ground truth asserts only)."""
import os
import shutil
import sys
import unittest

import rospy
import rostest

from rats_lab import scenario
from rats_lab.ros_io import TIDY_UP_DEFAULTS, run_from_params
from ros_helpers.ros_io import load_params


class TidyUp(unittest.TestCase):
    @classmethod
    def tearDownClass(cls):
        d = os.path.dirname(rospy.get_param("/rats_core/memory_file", ""))
        if os.path.basename(d).startswith("rats_tidy_up_test"):
            shutil.rmtree(d, ignore_errors=True)

    def test_tidy_up_puts_the_object_away(self):
        rospy.init_node("test_tidy_up")
        # the node's own ~variant, read as the node reads it ("" = the task file's: give)
        variant = load_params({"variant": TIDY_UP_DEFAULTS["variant"]}, "~")["variant"] or "give"
        report = run_from_params()
        print(scenario.format_report(report), file=sys.stderr, flush=True)
        out = os.path.join(os.environ.get("ROS_HOME", "/tmp"), "tidy_up_report.json")
        with open(out, "w") as f:       # for the post-mortem of a failed run (paths, handover log)
            f.write(scenario.to_json(report))
        mx = report["metrics"]
        self.assertEqual(mx["result"], "ok", scenario.format_report(report))
        self.assertEqual(mx["variant"], variant)
        self.assertEqual(mx["k"], scenario.K_EXPECTED[variant], mx)
        self.assertIsNotNone(mx["final_error_m"], "no ground truth of the object")
        self.assertLessEqual(mx["final_error_m"], scenario.PLACE_GOAL_M, scenario.format_report(report))
        truth = [r for r in report["steps"] if r["step"] == "truth"][0]
        self.assertTrue(truth["ok"], truth["detail"])
        self.assertTrue(report["ok"], scenario.format_report(report))


if __name__ == "__main__":
    rostest.rosrun("rats_lab", "tidy_up", TidyUp, sys.argv)
