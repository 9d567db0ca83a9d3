#!/usr/bin/env python3
"""rostest: the driver interface of both simulated youBots (SPEC §3, §10)."""
import time
import unittest

import rosgraph
import rospy
import rosservice
import rostest
import tf2_ros

from lab_sim.srv import PlaceObject, Reset
from lab_sim.testing import ARM_JOINTS, FINGERS, LabClient, SimClock
from ros_helpers.processes import wait_until

BOTH = {
    "arm_1/arm_controller/position_command": "brics_actuator/JointPositions",
    "arm_1/arm_controller/velocity_command": "brics_actuator/JointVelocities",
    "arm_1/gripper_controller/position_command": "brics_actuator/JointPositions",
    "arm_1/joint_states": "sensor_msgs/JointState",
    "joint_states": "sensor_msgs/JointState",
    "lab_sim/rejected": "std_msgs/String",
}
ROSE = {
    "cmd_vel": "geometry_msgs/Twist",
    "odom": "nav_msgs/Odometry",
    "base/joint_states": "sensor_msgs/JointState",
}
GLOBAL = {
    "/clock": "rosgraph_msgs/Clock",
    "/lab_sim/ground_truth/object": "geometry_msgs/PoseStamped",
    "/lab_sim/ground_truth/rose": "geometry_msgs/PoseStamped",
    "/lab_sim/ground_truth/dummy": "geometry_msgs/PoseStamped",
}
SERVICES = ["arm_1/switchOnMotors", "arm_1/switchOffMotors", "reconnect"]
BASE_SERVICES = ["base/switchOnMotors", "base/switchOffMotors"]   # Rose only: Dummy has no base


class Interfaces(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_lab_sim_interfaces")
        cls.clock = SimClock()
        assert wait_until(lambda: rosservice.get_service_type("/lab_sim/reset") is not None, 60), "no lab_sim"
        cls.dummy, cls.rose = LabClient("dummy"), LabClient("rose")
        assert cls.dummy.connected(30) and cls.rose.connected(30)

    def topic_types(self):
        return dict(rosgraph.Master("/test").getTopicTypes())

    def test_topics_have_driver_types(self):
        types = self.topic_types()
        want = dict(GLOBAL)
        for r in ("dummy", "rose"):
            want.update({"/%s/%s" % (r, k): v for k, v in BOTH.items()})
        want.update({"/rose/" + k: v for k, v in ROSE.items()})
        for topic, typ in sorted(want.items()):
            self.assertEqual(types.get(topic), typ, topic)

    def test_services_have_driver_types(self):
        for r, names in (("dummy", SERVICES), ("rose", SERVICES + BASE_SERVICES)):
            for s in names:
                name = "/%s/%s" % (r, s)
                self.assertTrue(wait_until(lambda: rosservice.get_service_type(name) is not None, 10), name)
                self.assertEqual(rosservice.get_service_type(name), "std_srvs/Empty", name)
        for s in BASE_SERVICES:
            self.assertIsNone(rosservice.get_service_type("/dummy/" + s), "Dummy has no base")
        self.assertEqual(rosservice.get_service_type("/lab_sim/reset"), "lab_sim/Reset")
        self.assertEqual(rosservice.get_service_type("/lab_sim/place_object"), "lab_sim/PlaceObject")
        self.assertEqual(rosservice.get_service_type("/lab_sim/place_object_by_hand"), "lab_sim/PlaceObject")
        self.assertEqual(rosservice.get_service_type("/lab_sim/inject_fault"), "lab_sim/InjectFault")

    def test_base_joint_states_carry_the_drivers_eight_names(self):
        from sensor_msgs.msg import JointState
        m = rospy.wait_for_message("/rose/base/joint_states", JointState, 10)
        self.assertEqual(list(m.name), ["wheel_joint_fl", "wheel_joint_fr", "wheel_joint_bl", "wheel_joint_br",
                                        "caster_joint_fl", "caster_joint_fr", "caster_joint_bl", "caster_joint_br"])
        self.assertEqual((len(m.position), len(m.velocity)), (8, 8))
        self.assertNotIn("/dummy/base/joint_states", self.topic_types())

    def test_joint_states_driver_order_and_convention(self):
        for c in (self.dummy, self.rose):
            m = c.js.get()
            self.assertEqual(list(m.name), ARM_JOINTS + FINGERS)
            self.assertEqual(len(m.position), 7)
            # fold at start: driver convention, all near the lower limits
            self.assertAlmostEqual(m.position[0], 0.0100692, delta=0.01)
            self.assertAlmostEqual(m.position[2], -0.015708, delta=0.01)

    def test_rates_and_clock(self):
        stamps = []
        sub = rospy.Subscriber("/rose/arm_1/joint_states", type(self.rose.js.msg),
                               lambda m: stamps.append(m.header.stamp.to_sec()))
        self.assertTrue(self.clock.sleep(2.0))
        sub.unregister()
        self.assertGreater(len(stamps), 20)
        rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
        self.assertAlmostEqual(rate, 50.0, delta=2.0)           # the driver's 50 Hz, in sim time
        self.assertTrue(rospy.get_param("/use_sim_time"))
        t0, w0 = self.clock.now(), time.monotonic()
        self.clock.sleep(3.0)
        ratio = (self.clock.now() - t0) / (time.monotonic() - w0)
        # paced at real_time_factor 2: never faster; slower only when the CPU is shared (speed is bench/).
        # 3 s of sim time: after a stall the loop catches up (up to 0.5 s wall), which over a short
        # window on a loaded machine reads as faster than the factor.
        self.assertLess(ratio, 2.0 * 1.15)
        self.assertGreater(ratio, 0.2)

    def test_tf_prefixed_links_from_robot_state_publisher(self):
        buf = tf2_ros.Buffer()
        tf2_ros.TransformListener(buf)
        for parent, child in (("rose/odom", "rose/eye_rgb_optical_frame"), ("rose/odom", "rose/laser_link"),
                              ("rose/base_footprint", "rose/gripper_finger_link_l"),
                              ("map", "dummy/arm_tool_link"), ("map", "hawk_rgb_optical_frame")):
            ok = wait_until(lambda: buf.can_transform(parent, child, rospy.Time(0)), 20)
            self.assertTrue(ok, "no tf %s -> %s" % (parent, child))
        t = buf.lookup_transform("map", "dummy/arm_tool_link", rospy.Time(0)).transform.translation
        # Dummy in fold on the table: tool point above the table top (0.40 m)
        self.assertGreater(t.z, 0.6)
        t = buf.lookup_transform("map", "hawk_rgb_optical_frame", rospy.Time(0)).transform.translation
        self.assertAlmostEqual(t.z, 2.2, delta=1e-6)
        t = buf.lookup_transform("rose/odom", "rose/laser_link", rospy.Time(0)).transform.translation
        self.assertAlmostEqual(t.z, 0.2, delta=0.03)

    def test_ground_truth_and_services(self):
        rospy.wait_for_service("/lab_sim/place_object", 10)
        place = rospy.ServiceProxy("/lab_sim/place_object", PlaceObject)
        res = place(2.5, 1.6, 0.4)
        self.assertTrue(res.success, res.message)
        from geometry_msgs.msg import PoseStamped
        got = []
        sub = rospy.Subscriber("/lab_sim/ground_truth/object", PoseStamped, got.append)
        ok = wait_until(lambda: got and abs(got[-1].pose.position.x - 2.5) < 1e-3, 10)
        sub.unregister()
        self.assertTrue(ok)
        self.assertEqual(got[-1].header.frame_id, "map")
        self.assertAlmostEqual(got[-1].pose.position.y, 1.6, delta=1e-3)
        bad = place(-3.0, 1.0, 0.0)
        self.assertFalse(bad.success)
        self.assertIn("outside", bad.message)
        by_hand = rospy.ServiceProxy("/lab_sim/place_object_by_hand", PlaceObject)
        res = by_hand(2.2, 1.7, 0.1)                 # noise off: on the mark exactly
        self.assertTrue(res.success, res.message)
        self.assertIn("by hand", res.message)
        self.assertFalse(by_hand(-3.0, 1.0, 0.0).success)
        rose = self.rose.truth.get()
        self.assertAlmostEqual(rose.pose.position.x, 1.6, delta=1e-3)
        self.assertEqual(rose.header.frame_id, "map")
        dummy = self.dummy.truth.get()
        self.assertAlmostEqual(dummy.pose.position.z, 0.40, delta=1e-3)
        reset = rospy.ServiceProxy("/lab_sim/reset", Reset)
        bad = reset(-1)  # the seed must be >= 0: a failure with the reason, not a success
        self.assertFalse(bad.success)
        self.assertTrue(bad.message.strip(), "a failed reset says why")
        res = reset(5)
        self.assertTrue(res.success, res.message)


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "lab_sim_interfaces", Interfaces)
