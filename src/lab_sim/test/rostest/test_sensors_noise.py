#!/usr/bin/env python3
"""rostest: lab_sim's sensor noise through ROS (sim.launch with noise on).

- Hawk: every floor pixel's true point is where its ray meets z = 0 (pose from tf, intrinsics
  from lab.yaml); the published point minus that point is the lab file's bias field drifted by
  the lab's seed (noise.hawk_bias_drifted; block
  medians within 2 mm plus the correlated noise's share) plus the depth model's error, whose std
  is the model's own (white sigma(z) = 1.2 mm + 1.9 mm (z - 0.4)^2, correlated part,
  disparity quantization);
- Rose's scan: a per-scan bias of sigma scan_bias_sigma, and range noise sigma = 1 % of the range,
  never beyond 3 % (beams beside range jumps, where mixed returns live, left out).
"""
import unittest

import numpy as np
import rospy
import rostest
from sensor_msgs.msg import LaserScan, PointCloud2

from lab_sim.sensors import noise
from lab_sim.sensors.camera import camera_config
from ros_helpers.clouds import from_cloud_msg
from ros_helpers.ros_io import TfLookup

import test_sensors as ts  # the helpers of the exact suite (same directory)

LAB = ts.LAB


class SensorNoise(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_lab_sim_sensor_noise")
        cls.tf = TfLookup()
        assert ts.wait_until(lambda: rospy.get_time() > 0.5, ts.WALL_S), "no /clock"

    def test_hawk_bias_field_and_depth_noise(self):
        depth_cfg, _, bias_cfg = noise.noise_configs(LAB["noise"])
        self.assertTrue(bias_cfg["enabled"] and depth_cfg["enabled"])
        cam = camera_config(LAB["cameras"]["hawk"])
        T = self.tf.lookup("map", "hawk_rgb_optical_frame", None, 30.0)
        sub = ts.Latest(ts.HAWK_TOPIC, PointCloud2)
        try:
            msg = sub.wait(1)
        finally:
            sub.close()
        self.assertIsNotNone(msg, "no Hawk cloud")
        xyz, _ = from_cloud_msg(msg)
        H, W = xyz.shape[:2]
        u, v = np.meshgrid(np.arange(W), np.arange(H))
        rays = np.stack([(u - cam["cx"]) / cam["fx"], (v - cam["cy"]) / cam["fy"], np.ones(u.shape)], -1)
        d_map = rays @ T[:3, :3].T                     # ray directions in map (z_opt = 1)
        o = T[:3, 3]
        t = -o[2] / d_map[..., 2]                        # = the true optical z of the floor hit
        p_true = o + d_map * t[..., None]
        meas = xyz.astype(np.float64) @ T[:3, :3].T + o
        # the field of the day: the fixed one drifted by the lab's seed
        bias_cfg = noise.hawk_bias_drifted(bias_cfg, int(rospy.get_param("/lab_sim/seed")), T)
        b = noise.hawk_bias_offset(p_true.reshape(-1, 3), bias_cfg, T).reshape(H, W, 3)
        floor = (np.isfinite(meas[..., 2]) & (t > cam["near"] + 0.05) & (t < cam["far"] - 0.05)
                 & (np.linalg.norm(meas - p_true, axis=-1) < 0.2) & (np.abs(meas[..., 2]) < 0.05))
        self.assertGreater(floor.mean(), 0.5)
        # bias field: in 4 x 4 image blocks, the median of (residual - field) is ~0
        # (the depth noise is symmetric along each ray; the median ignores the few pixels on the
        # low distractor blocks that pass the floor test)
        resid = meas - p_true
        n_cells = (H // 4 / depth_cfg["corr_px"]) * (W // 4 / depth_cfg["corr_px"])
        slack = 3.0 * depth_cfg["corr_rel"] * float(noise.depth_sigma(2.5, depth_cfg)) / np.sqrt(n_cells)
        worst, biggest = 0.0, 0.0
        for rows in np.array_split(np.arange(H), 4):
            for cols in np.array_split(np.arange(W), 4):
                m = floor[np.ix_(rows, cols)]
                if m.sum() < 2000:
                    continue
                want = b[np.ix_(rows, cols)][m]
                got = np.median(resid[np.ix_(rows, cols)][m] - want, axis=0)   # ~0 if as modelled
                want = want.mean(axis=0)
                worst = max(worst, float(np.abs(got[:2]).max()))
                biggest = max(biggest, float(np.linalg.norm(want[:2])))
        rospy.loginfo("hawk bias: largest block bias %.1f mm, worst block error %.2f mm",
                      1e3 * biggest, 1e3 * worst)
        self.assertGreater(biggest, 0.01, "the lab's bias field is a few cm")
        self.assertLess(worst, 0.002 + slack)
        # depth noise: the optical-z residual after removing the bias' z component
        b_opt_z = (b @ T[:3, :3])[..., 2]
        dz = xyz[..., 2].astype(np.float64) - t - b_opt_z
        for lo, hi in ((1.0, 1.8), (1.8, 2.6), (2.6, 3.4)):
            m = floor & (t >= lo) & (t < hi)
            if m.sum() < 5000:
                continue
            want = float(np.mean(noise.depth_error_std(t[m], depth_cfg, cam["fx"])))
            ratio = np.std(dz[m]) / want
            rospy.loginfo("depth noise z in [%.1f, %.1f): std %.1f mm = %.3f x the model's over %d px",
                          lo, hi, 1e3 * np.std(dz[m]), ratio, m.sum())
            self.assertAlmostEqual(ratio, 1.0, delta=0.15)

    def test_scan_noise_band(self):
        _, laser_cfg, _ = noise.noise_configs(LAB["noise"])
        scans = []
        for _ in range(30):
            scans.append(np.array(rospy.wait_for_message("/rose/scan", LaserScan, ts.WALL_S).ranges))
        r = np.array(scans)
        fin = np.all(np.isfinite(r), axis=0) & np.all(r < 3.8, axis=0)
        mean = r.mean(axis=0)
        jump = np.zeros_like(fin)
        step = np.abs(np.diff(np.where(np.isfinite(mean), mean, 10.0))) > 0.5 * laser_cfg["mixed_jump"]
        jump[:-1] |= step
        jump[1:] |= step
        fin &= ~np.convolve(jump, np.ones(5), "same").astype(bool)   # 2 beams either side of edges
        self.assertGreater(fin.sum(), 300)
        dev = r[:, fin] - mean[fin]
        scan_bias = np.median(dev, axis=1)               # one offset per scan
        rospy.loginfo("scan bias per scan: std %.1f mm (model %.1f mm)", 1e3 * np.std(scan_bias),
                      1e3 * laser_cfg["scan_bias_sigma"])
        self.assertAlmostEqual(np.std(scan_bias), laser_cfg["scan_bias_sigma"],
                               delta=0.4 * laser_cfg["scan_bias_sigma"] + 0.001)
        rel = (dev - scan_bias[:, None]) / mean[fin]
        std = np.sqrt(np.sum(rel ** 2) / (rel.size - fin.sum()))   # per-beam means removed
        rospy.loginfo("scan noise: relative std %.4f, max |dev| %.4f", std, np.abs(rel).max())
        self.assertAlmostEqual(std, laser_cfg["sigma_rel"], delta=0.0015)
        self.assertLess(np.abs(rel).max(), laser_cfg["clip_rel"] + 0.015)   # clip (+ mean/bias estimates)
        # noise is drawn per scan: consecutive scans differ
        self.assertFalse(np.array_equal(r[0], r[1]))


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "test_lab_sim_sensor_noise", SensorNoise)
