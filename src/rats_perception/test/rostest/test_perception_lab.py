#!/usr/bin/env python3
"""rostest: Hawk and Eye against lab_sim's ground truth over seeded placements."""
import math
import os
import sys
import time
import unittest

import numpy as np
import rospy
import rostest
from geometry_msgs.msg import PoseStamped

from lab_sim.srv import PlaceObject
from lab_sim.testing import LabClient
from ros_helpers.processes import wait_until
from rats import RatsError
from rats.ros_io.client import RatsClient
from rats_msgs.error_codes import ErrorCode

from rats_perception import hawk_correction as hc
from rats_perception.calibration import disjoint_placements
from rats_perception.hawk import default_calibration_file
from rats_perception.common import yaw_mod_pi
from rats_perception.ros_io import TfLookup

OBJ = {"color": {"hsv_min": [310.0, 0.45, 0.55], "hsv_max": [350.0, 1.0, 1.0]}, "size": [0.060, 0.018, 0.012]}
CANDLE = dict(zip(["arm_joint_%d" % i for i in range(1, 6)], [2.94961, 1.13446, -2.54818, 1.78896, 2.92343]))
KEEP_AWAY = [(2.6, 1.8), (3.2, 0.9), (0.7, 2.2)]  # lab.yaml's distractors
UNDER_ROSE = (1.6, 1.2, 0.55, 0.4)                 # (cx, cy, half x, half y): Rose's start


def pose_matrix(p):
    q = p.pose.orientation
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    t = np.eye(4)
    t[:3, :3] = [[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]]
    t[:3, 3] = [p.pose.position.x, p.pose.position.y, p.pose.position.z]
    return t, yaw


class PerceptionLab(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_perception_lab")
        cls.n = int(rospy.get_param("~placements", 10))
        cls.rng = np.random.default_rng(int(rospy.get_param("~seed", 42)))
        rospy.wait_for_service("/lab_sim/place_object", timeout=60.0)
        cls.place = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)
        cls.client = RatsClient(connect_timeout=30.0)
        cls.tf = TfLookup()
        cls.rose = LabClient("rose")
        cls.gt = {}
        cls.subs = [rospy.Subscriber("/lab_sim/ground_truth/" + k, PoseStamped,
                                     lambda m, k=k: cls.gt.__setitem__(k, m), queue_size=1) for k in ("object", "rose")]
        assert wait_until(lambda: "object" in cls.gt and "rose" in cls.gt, 30.0), "no ground truth"

    @classmethod
    def tearDownClass(cls):
        import shutil
        # the core's temporary memory file (perception_lab.test puts it in its own /tmp directory)
        d = os.path.dirname(rospy.get_param("/rats_core/memory_file", ""))
        if d.startswith("/tmp/rats_perception_lab"):
            shutil.rmtree(d, ignore_errors=True)

    def put(self, x, y, yaw):
        r = self.place(x, y, yaw)
        self.assertTrue(r.success, r.message)
        t0 = rospy.Time.now().to_sec()
        # the object is reset onto the floor; let it settle and the truth catch up (sim time, wall-bounded)
        wait_until(lambda: rospy.Time.now().to_sec() > t0 + 0.3, 10.0)
        wait_until(lambda: math.hypot(self.gt["object"].pose.position.x - x, self.gt["object"].pose.position.y - y) < 0.01, 5.0)
        return self.gt["object"]

    def test_1_eye_refuses_while_folded(self):
        with self.assertRaises(RatsError) as e:
            self.client.call("eye", "find_obj_near", {"object": OBJ}, timeout=30.0)
        self.assertEqual(e.exception.code, ErrorCode.PRECONDITION)
        self.assertIn("candle", e.exception.message)

    def test_3_eye_within_5mm(self):
        self.assertTrue(self.rose.connected(15.0))
        self.assertTrue(self.rose.move_arm(CANDLE, timeout=40.0), "Rose's arm did not reach candle")
        time.sleep(0.5)
        base, _ = pose_matrix(self.gt["rose"])
        cam = base @ self.tf.lookup("rose/base_footprint", "rose/eye_rgb_optical_frame", None, 5.0)
        arm = base @ self.tf.lookup("rose/base_footprint", "rose/arm_link_0", None, 5.0)
        t = -cam[2, 3] / cam[2, 2]
        centre = cam[:3, 3] + t * cam[:3, 2]
        errs, yerrs = [], []
        for i in range(self.n):
            x = centre[0] + self.rng.uniform(-0.05, 0.05)
            y = centre[1] + self.rng.uniform(-0.07, 0.07)
            yaw = self.rng.uniform(-math.pi / 2, math.pi / 2)
            gt = self.put(x, y, yaw)
            res = self.client.call("eye", "find_obj_near", {"object": OBJ}, timeout=30.0)
            pos = res["position"]
            self.assertEqual(pos["frame"], "rose/arm_link_0")
            g, gyaw = pose_matrix(gt)
            top = np.linalg.inv(arm) @ np.array([g[0, 3], g[1, 3], g[2, 3] + OBJ["size"][2] / 2, 1.0])
            err = float(np.linalg.norm(np.array(pos["xyz"]) - top[:3]))
            arm_yaw = math.atan2(arm[1, 0], arm[0, 0])
            yerr = abs(yaw_mod_pi(pos["yaw"] - (gyaw - arm_yaw)))
            rospy.loginfo("eye %d: (%.3f, %.3f) error %.1f mm, yaw %.1f deg", i, x, y, err * 1e3, math.degrees(yerr))
            errs.append(err)
            yerrs.append(yerr)
        rospy.loginfo("eye over %d placements: mean %.1f mm, max %.1f mm, max yaw %.1f deg", len(errs),
                      1e3 * np.mean(errs), 1e3 * max(errs), math.degrees(max(yerrs)))
        self.assertLess(max(errs), 0.005, "eye errors (mm): %s" % [round(e * 1e3, 1) for e in errs])
        self.assertLess(max(yerrs), math.radians(5.0))

    def test_2_hawk_within_5cm(self):
        """Seeded placements disjoint from the calibration spots (lab.yaml's lens field, noise on):
        every one within the 5 cm goal, median <= 3 cm with our correction (its own residual
        ~0.5 cm plus the field's drift between the calibration's lab seed and this one, lab.yaml
        noise.hawk_bias.drift_sigma: ~1 cm per axis, up to ~2.5 cm in 95 % of seeds; no
        calibration can know it); the thesis' model (same calibration data, reported for
        comparison) leaves more."""
        spots = disjoint_placements(self.rng, self.n, keep_away=KEEP_AWAY, exclude_boxes=[UNDER_ROSE])
        calib = hc.Calibration.load(default_calibration_file())
        thesis = calib.model("thesis")
        errs, thesis_errs = [], []
        for i, (x, y, yaw) in enumerate(spots):
            gt = self.put(x, y, yaw)
            rospy.loginfo("hawk %d: object placed at (%.3f, %.3f, yaw %.2f)", i, x, y, yaw)
            res = self.client.call("hawk", "find_obj", {"object": OBJ}, timeout=40.0)
            pos = res["position"]
            self.assertEqual(pos["frame"], "map")
            self.assertTrue(res["calibrated"])
            self.assertEqual(res["correction"], "tps")
            tx, ty = gt.pose.position.x, gt.pose.position.y
            err = math.hypot(pos["xyz"][0] - tx, pos["xyz"][1] - ty)
            raw = math.hypot(res["raw_xy"][0] - tx, res["raw_xy"][1] - ty)
            th = float(hc.residuals(thesis, [res["raw_xy"]], [[tx, ty]])[0])
            rospy.loginfo("hawk %d: (%.2f, %.2f) error %.1f cm (thesis model %.1f cm, uncorrected %.1f cm)",
                          i, x, y, err * 100, th * 100, raw * 100)
            errs.append(err)
            thesis_errs.append(th)
        rospy.loginfo("hawk over %d placements: median %.1f cm, max %.1f cm; thesis model median %.1f cm, max %.1f cm",
                      len(errs), 100 * np.median(errs), 100 * max(errs), 100 * np.median(thesis_errs), 100 * max(thesis_errs))
        self.assertLess(max(errs), 0.05, "hawk errors (cm): %s" % [round(e * 100, 1) for e in errs])
        self.assertLessEqual(np.median(errs), 0.03, "hawk errors (cm): %s" % [round(e * 100, 1) for e in errs])
        self.assertGreater(np.median(thesis_errs), np.median(errs))

    def test_4_hawk_through_core_memory(self):
        from rats.ros_io.memory_client import CoreMemory
        mem = CoreMemory(timeout=10.0)
        mem.set("objects/eraser", {"color": OBJ["color"], "size": OBJ["size"]})
        gt = self.put(2.2, 1.7, 0.3)
        # path form: hawk reads color/size and writes objects/eraser/position
        res = self.call_when_registered("hawk", "find_obj", {"object": "objects/eraser"})
        pos = mem.get("objects/eraser/position")
        self.assertEqual(pos, res["position"])
        self.assertEqual((pos["frame"], pos["source"]), ("map", "hawk"))
        self.assertLess(math.hypot(pos["xyz"][0] - gt.pose.position.x, pos["xyz"][1] - gt.pose.position.y), 0.05)
        # $ref form: the framework resolves it and writes the changed object back
        mem.delete("objects/eraser/position")
        self.client.call("hawk", "find_obj", {"object": {"$ref": "objects/eraser"}}, timeout=40.0)
        self.assertEqual(mem.get("objects/eraser/position")["source"], "hawk")

    def test_5_laser_walls_from_rose_scan(self):
        """Rose's Hokuyo scans: fit_lines_2d finds the east wall, nearest_parallel_line the north
        wall perpendicular to it (not the window recess), both where the truth says. lab.yaml draws
        a range bias per scan (noise.laser.scan_bias_sigma, 2 cm): one scan's walls are off by
        that much, so the distances are averaged over 20 scans (2 s at 10 Hz, Rose standing)."""
        from sensor_msgs.msg import LaserScan
        import rats_perception as rp
        base, _ = pose_matrix(self.gt["rose"])
        found = {"east": [], "north": []}
        lx = ly = None
        for _ in range(20):
            scan = rospy.wait_for_message("/rose/scan", LaserScan, timeout=20.0)
            r = np.array(scan.ranges, dtype=float)
            a = scan.angle_min + scan.angle_increment * np.arange(len(r))
            r[(r < scan.range_min) | (r > scan.range_max)] = np.nan
            pts = np.column_stack([r * np.cos(a), r * np.sin(a)])
            walls = rp.innermost_lines(rp.fit_lines_2d(pts, threshold=0.05, max_lines=4, min_inliers=30), min_inliers=30)
            laser = base @ self.tf.lookup("rose/base_footprint", scan.header.frame_id, None, 5.0)
            lx, ly, lyaw = laser[0, 3], laser[1, 3], math.atan2(laser[1, 0], laser[0, 0])
            # east wall x = 0 and north wall y = 0 in map, seen from the laser: distances lx and ly.
            # The east wall is the strong line; the north wall is perpendicular to it (the room's
            # known geometry): fitting it with that normal fixed cannot bridge into the recess.
            for l in walls:
                world_angle = l["angle"] + lyaw
                if abs(math.cos(world_angle) + 1) < 0.05:     # normal towards -x: the east wall
                    found["east"].append(l["distance"])
                    north_angle = min((l["angle"] + s * math.pi / 2 for s in (-1, 1)),
                                      key=lambda a: abs(math.sin(a + lyaw) + 1))
                    north = rp.nearest_parallel_line(pts, north_angle, threshold=0.03, min_inliers=30)
                    if north is not None:
                        found["north"].append(north["distance"])
                    break
        rospy.loginfo("laser walls over 20 scans: east %s, north %s (truth east %.3f, north %.3f)",
                      np.round(found["east"], 3).tolist(), np.round(found["north"], 3).tolist(), lx, ly)
        self.assertGreaterEqual(len(found["east"]), 15)
        self.assertGreaterEqual(len(found["north"]), 15)
        self.assertAlmostEqual(float(np.mean(found["east"])), lx, delta=0.015)
        self.assertAlmostEqual(float(np.mean(found["north"])), ly, delta=0.015)

    def call_when_registered(self, member, action, params, timeout=30.0):
        """The member finds the core within a few seconds of its start; retry until it does."""
        deadline = time.monotonic() + timeout
        while True:
            try:
                return self.client.call(member, action, params, timeout=40.0)
            except RatsError as e:
                if e.code != ErrorCode.MEMBER_LOST or time.monotonic() > deadline:
                    raise
                time.sleep(0.5)


if __name__ == "__main__":
    rostest.rosrun("rats_perception", "perception_lab", PerceptionLab, sys.argv)
