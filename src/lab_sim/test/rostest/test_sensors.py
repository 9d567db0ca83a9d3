#!/usr/bin/env python3
"""rostest: lab_sim's sensors through ROS (sim.launch, noise off).

- /hawk/depth_registered/points and /rose/eye/depth_registered/points: organized 640x480
  XYZRGB in their optical frames; the object's pixels (found from /lab_sim/ground_truth/object
  and tf) have the object's colour and lie at its position;
- /rose/scan: Hokuyo URG-04LX geometry; the east wall, the north wall's window recess and the
  south wall at the distances the lab file gives;
- a camera nobody subscribes to is not rendered: the bridge's CPU time per simulated second
  rises by the render cost only while a subscriber is connected.
"""
import functools
import math
import os
import threading
import unittest
import xmlrpc.client

import numpy as np
import rosgraph
import rospy
import rostest
import yaml
from brics_actuator.msg import JointPositions, JointValue
from geometry_msgs.msg import PoseStamped
from lab_sim.srv import PlaceObject
from sensor_msgs.msg import JointState, LaserScan, PointCloud2

from lab_sim import testing
from lab_sim.sensors.camera import camera_config
from ros_helpers.clouds import from_cloud_msg
from lab_sim.sensors.testing import rgb_to_hsv
from ros_helpers.ros_io import TfLookup
from ros_helpers.transforms import msg_matrix as matrix  # geometry_msgs Transform or Pose -> 4x4

LAB = yaml.safe_load(open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..",
                                       "config", "lab.yaml")))
HAWK_TOPIC = "/hawk/depth_registered/points"
EYE_TOPIC = "/rose/eye/depth_registered/points"
WALL_S = 60.0   # every wait is bounded in wall-clock seconds


# lab_sim.testing's bounded poll, at 20 Hz here (some predicates ask the master)
wait_until = functools.partial(testing.wait_until, period=0.05)


def in_hsv_range(hsv, lo, hi):
    h, s, v = hsv[..., 0], hsv[..., 1], hsv[..., 2]
    hue = (h >= lo[0]) & (h <= hi[0]) if lo[0] <= hi[0] else (h >= lo[0]) | (h <= hi[0])
    return hue & (s >= lo[1]) & (s <= hi[1]) & (v >= lo[2]) & (v <= hi[2])


class Latest(object):
    """Keeps the newest message of a topic; counts them."""

    def __init__(self, topic, msg_type):
        self.msg, self.count = None, 0
        self.lock = threading.Lock()
        self.sub = rospy.Subscriber(topic, msg_type, self.cb, queue_size=1, buff_size=2 ** 25)

    def cb(self, msg):
        with self.lock:
            self.msg, self.count = msg, self.count + 1

    def wait(self, n=1, timeout=WALL_S):
        c0 = self.count
        ok = wait_until(lambda: self.count >= c0 + n, timeout)
        return self.msg if ok else None

    def close(self):
        self.sub.unregister()


class Sensors(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_lab_sim_sensors")
        cls.tf = TfLookup()
        ok = wait_until(lambda: rosgraph.Master("/t").getSystemState() and
                        any(t == HAWK_TOPIC for t, _ in rospy.get_published_topics()), WALL_S)
        assert ok, "lab_sim does not publish %s" % HAWK_TOPIC
        assert wait_until(lambda: rospy.get_time() > 0.5, WALL_S), "no /clock"
        cls.cam = camera_config(LAB["cameras"]["hawk"])
        cls.obj_cfg = LAB["object"]

    def lookup(self, target, source):
        return self.tf.lookup(target, source, None, 30.0)   # the latest, bounded in wall time

    def ground_truth(self, name):
        msg = rospy.wait_for_message("/lab_sim/ground_truth/" + name, PoseStamped, WALL_S)
        self.assertEqual(msg.header.frame_id, "map")
        return matrix(msg.pose)

    def check_cloud_layout(self, msg, frame):
        self.assertEqual(msg.header.frame_id, frame)
        self.assertEqual((msg.height, msg.width), (480, 640))
        self.assertFalse(msg.is_dense)
        self.assertEqual([(f.name, f.offset, f.datatype) for f in msg.fields],
                         [("x", 0, 7), ("y", 4, 7), ("z", 8, 7), ("rgb", 16, 7)])
        self.assertEqual((msg.point_step, msg.row_step), (32, 32 * 640))
        self.assertEqual(len(msg.data), 480 * 640 * 32)
        xyz, rgb = from_cloud_msg(msg)
        z = xyz[..., 2]
        valid = np.isfinite(z)
        if valid.any():
            cam = LAB["cameras"]["eye" if "eye" in frame else "hawk"]
            self.assertGreaterEqual(z[valid].min(), cam["near"] - 1e-3)
            self.assertLessEqual(z[valid].max(), cam["far"] + 1e-3)
        return xyz, rgb

    def place_object(self, x, y, yaw):
        rospy.wait_for_service("/lab_sim/place_object", WALL_S)
        res = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)(x, y, yaw)
        self.assertTrue(res.success, res.message)

        def there():
            c = self.ground_truth("object")[:3, 3]
            return abs(c[0] - x) < 0.005 and abs(c[1] - y) < 0.005
        self.assertTrue(wait_until(there, WALL_S, period=0.1), "object not at (%g, %g)" % (x, y))

    def check_object_pixels(self, xyz, rgb, T_map_cam, cam, min_pixels):
        """The object's projection has the object's colour, and the object-coloured pixels are
        the object: their points lie on it (noise off)."""
        T_obj = self.ground_truth("object")
        c_map = T_obj[:3, 3]
        T_cam_map = np.linalg.inv(T_map_cam)
        q = T_cam_map[:3, :3] @ c_map + T_cam_map[:3, 3]
        self.assertGreater(q[2], 0.0, "object behind the camera")
        u = cam["fx"] * q[0] / q[2] + cam["cx"]
        v = cam["fy"] * q[1] / q[2] + cam["cy"]
        self.assertTrue(0 <= u < 640 and 0 <= v < 480, "object projects outside the image: %s" % ((u, v),))
        ui, vi = int(round(u)), int(round(v))
        hsv = rgb_to_hsv(rgb)
        is_obj = in_hsv_range(hsv, self.obj_cfg["hsv_min"], self.obj_cfg["hsv_max"])
        win = is_obj[max(vi - 2, 0):vi + 3, max(ui - 2, 0):ui + 3]
        self.assertTrue(win.any(), "no object-coloured pixel at the object's projection (%d, %d): "
                        "hsv there %s" % (ui, vi, hsv[vi, ui]))
        self.assertGreaterEqual(is_obj.sum(), min_pixels)
        pts = xyz[is_obj].astype(np.float64)
        pts = pts[np.isfinite(pts[:, 2])]
        pm = pts @ T_map_cam[:3, :3].T + T_map_cam[:3, 3]
        dist = np.linalg.norm(pm - c_map, axis=1)
        half_diag = 0.5 * np.linalg.norm(self.obj_cfg["size"])
        self.assertGreater(len(pm), 0)
        self.assertLess(np.percentile(dist, 95), half_diag + 0.005,
                        "object-coloured points not on the object")
        return is_obj.sum()

    # ---------------------------------------------------------------------------------------
    def test_1_unsubscribed_cameras_are_not_rendered(self):
        """CPU seconds the bridge spends per simulated second: without camera subscribers vs
        with the Hawk subscribed (5 Hz, each frame tens of ms of rendering)."""
        master = rosgraph.Master("/test_lab_sim_sensors")
        pid = xmlrpc.client.ServerProxy(master.lookupNode("/lab_sim")).getPid("/t")[2]
        tick = os.sysconf("SC_CLK_TCK")

        def cpu():
            with open("/proc/%d/stat" % pid) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / float(tick)

        def cpu_per_sim_s(span=3.0):
            c0, t0 = cpu(), rospy.get_time()
            self.assertTrue(wait_until(lambda: rospy.get_time() >= t0 + span, WALL_S))
            return (cpu() - c0) / (rospy.get_time() - t0)

        # nobody subscribes to either camera here
        for topic in (HAWK_TOPIC, EYE_TOPIC):
            pubs = [n for t, ns in master.getSystemState()[1] if t == topic for n in ns]
            self.assertEqual(pubs, [], "someone subscribes to %s: %s" % (topic, pubs))
        idle = cpu_per_sim_s()
        hawk = Latest(HAWK_TOPIC, PointCloud2)
        try:
            self.assertIsNotNone(hawk.wait(2), "no Hawk cloud with a subscriber")
            busy = cpu_per_sim_s()
            n = hawk.count
        finally:
            hawk.close()
        rospy.loginfo("bridge CPU per sim second: %.3f s idle, %.3f s with the Hawk subscribed", idle, busy)
        self.assertGreater(n, 5)
        # 5 frames per sim second cost at least 0.1 s CPU; nothing of it without a subscriber
        self.assertGreater(busy - idle, 0.1, "idle %.3f s, busy %.3f s" % (idle, busy))

    def test_2_hawk_cloud_organized_coloured_object_in_colour(self):
        self.place_object(3.0, 2.2, 0.4)       # in the Hawk's floor view, clear of robots and blocks
        sub = Latest(HAWK_TOPIC, PointCloud2)
        try:
            sub.wait(1)
            msg = sub.wait(1)                  # rendered after the placement
        finally:
            sub.close()
        self.assertIsNotNone(msg, "no Hawk cloud")
        xyz, rgb = self.check_cloud_layout(msg, "hawk_rgb_optical_frame")
        valid = np.isfinite(xyz[..., 2])
        self.assertGreater(valid.mean(), 0.8, "the Hawk sees the floor in most pixels")
        self.assertGreater(len(np.unique(rgb.reshape(-1, 3), axis=0)), 20, "cloud is not coloured")
        T_map_hawk = self.lookup("map", "hawk_rgb_optical_frame")
        # the floor (noise off): points with z < 2 mm make up most of the view
        pm = xyz.reshape(-1, 3)[valid.ravel()].astype(np.float64) @ T_map_hawk[:3, :3].T + T_map_hawk[:3, 3]
        self.assertGreater(np.mean(np.abs(pm[:, 2]) < 0.002), 0.8)
        n = self.check_object_pixels(xyz, rgb, T_map_hawk, self.cam, min_pixels=10)
        rospy.loginfo("Hawk: %d object pixels", n)

    def test_3_scan_geometry_and_walls(self):
        scan = rospy.wait_for_message("/rose/scan", LaserScan, WALL_S)
        self.assertEqual(scan.header.frame_id, "rose/laser_link")
        inc = 2 * math.pi / 1024
        self.assertEqual(len(scan.ranges), 682)
        self.assertAlmostEqual(scan.angle_increment, inc, places=6)
        self.assertAlmostEqual(scan.angle_min, -681 / 2.0 * inc, places=5)
        self.assertAlmostEqual(scan.angle_max, 681 / 2.0 * inc, places=5)
        self.assertAlmostEqual(scan.range_max, 4.0, places=6)
        self.assertAlmostEqual(scan.scan_time, 0.1, places=6)
        # where the laser is: ground truth base pose + the URDF's base -> laser transform
        T_laser = self.ground_truth("rose") @ self.lookup("rose/base_footprint", "rose/laser_link")
        x, y, z = T_laser[:3, 3]
        yaw = math.atan2(T_laser[1, 0], T_laser[0, 0])
        r = np.array(scan.ranges)
        a = scan.angle_min + scan.angle_increment * np.arange(len(r))

        def beam_towards(world_angle):
            rel = (world_angle - yaw + math.pi) % (2 * math.pi) - math.pi
            i = int(np.argmin(np.abs(a - rel)))
            self.assertLess(abs(a[i] - rel), inc, "direction %.2f outside the scan" % world_angle)
            return r[i], a[i] + yaw

        room_x, room_y = LAB["room"]["size"]
        # east wall (x = 0), along -x
        rng, ang = beam_towards(math.pi)
        self.assertAlmostEqual(rng, x / abs(math.cos(ang)), delta=0.01)
        # north wall (y = 0) along -y: a window recess in front of the laser counts its depth
        niche = [rc for rc in LAB["room"]["recesses"]
                 if rc["x"][0] < x < rc["x"][1] and rc["z"][0] < z < rc["z"][1]]
        expect = y + (niche[0]["depth"] if niche else 0.0)
        rng, ang = beam_towards(-math.pi / 2)
        self.assertAlmostEqual(rng, expect / abs(math.sin(ang)), delta=0.01)
        # south wall (y = room_y) along +y, if within range
        rng, ang = beam_towards(math.pi / 2)
        far = (room_y - y) / abs(math.sin(ang))
        if far <= 4.0:
            self.assertAlmostEqual(rng, far, delta=0.01)
        else:
            self.assertTrue(math.isinf(rng) or rng > 4.0)
        # most beams see a wall (Rose stands in the room, facing the east wall)
        self.assertGreater(np.mean(np.isfinite(r)), 0.5)

    def test_4_eye_cloud_in_candle(self):
        """With Rose's arm in candle the eye looks at the floor in front of the base."""
        from youbot_lab_description.urdf import load_geometry
        candle = load_geometry()["candle"]
        names = ["arm_joint_%d" % i for i in range(1, 6)]
        pub = rospy.Publisher("/rose/arm_1/arm_controller/position_command", JointPositions,
                              queue_size=1, latch=True)
        self.assertTrue(wait_until(lambda: pub.get_num_connections() > 0, WALL_S))
        cmd = JointPositions(positions=[JointValue(joint_uri=n, unit="rad", value=v)
                                        for n, v in zip(names, candle)])
        pub.publish(cmd)

        def in_candle():
            js = rospy.wait_for_message("/rose/arm_1/joint_states", JointState, 10)
            q = dict(zip(js.name, js.position))
            return all(abs(q[n] - v) < 0.01 for n, v in zip(names, candle))
        self.assertTrue(wait_until(in_candle, WALL_S, period=0.2), "Rose's arm does not reach candle")
        T_map_eye = self.ground_truth("rose") @ self.lookup("rose/base_footprint",
                                                            "rose/eye_rgb_optical_frame")
        # put the object where the eye's optical axis meets the floor
        o, d = T_map_eye[:3, 3], T_map_eye[:3, 2]
        self.assertLess(d[2], -0.5, "in candle the eye looks down")
        hit = o - d * (o[2] / d[2])
        self.place_object(hit[0], hit[1], 0.0)
        sub = Latest(EYE_TOPIC, PointCloud2)
        try:
            sub.wait(1)
            msg = sub.wait(1)        # a frame rendered after the arm settled and the placement
        finally:
            sub.close()
        self.assertIsNotNone(msg, "no eye cloud")
        xyz, rgb = self.check_cloud_layout(msg, "rose/eye_rgb_optical_frame")
        valid = np.isfinite(xyz[..., 2])
        self.assertGreater(valid.mean(), 0.5, "in candle the eye sees the floor (>= near) in most pixels")
        pm = xyz.reshape(-1, 3)[valid.ravel()].astype(np.float64) @ T_map_eye[:3, :3].T + T_map_eye[:3, 3]
        self.assertGreater(np.mean(np.abs(pm[:, 2]) < 0.002), 0.5, "the eye's floor points are at z = 0")
        n = self.check_object_pixels(xyz, rgb, T_map_eye, camera_config(LAB["cameras"]["eye"]),
                                     min_pixels=100)
        rospy.loginfo("Eye: %d object pixels", n)


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "test_lab_sim_sensors", Sensors)
