"""ROS wiring of the scenario driver (the `tidy_up` node and the smoke test use it)."""
import os
import threading

import numpy as np
import rospkg
import rospy
import tf2_ros
import yaml
from geometry_msgs.msg import Point, Pose, PoseStamped

from rats.client import RatsClient
from rats.member_runtime import CoreMemory
from rats_lab import scenario


def pose_matrix(pose):
    """4x4 of a geometry_msgs/Pose."""
    q, p = pose.orientation, pose.position
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w), p.x],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w), p.y],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y), p.z],
                     [0, 0, 0, 1]])


class GroundTruth:
    """Latest /lab_sim/ground_truth/{object,rose} — for the report's error columns only; no RATS
    node reads them."""

    def __init__(self, object_height, ns="/lab_sim/ground_truth/"):
        self._lock = threading.Lock()
        self._poses = {}
        self._half_h = 0.5 * float(object_height)
        self._tf = tf2_ros.Buffer()
        self._tf_listener = tf2_ros.TransformListener(self._tf)
        self._subs = [rospy.Subscriber(ns + k, PoseStamped, self._cb, callback_args=k, queue_size=1)
                      for k in ("object", "rose")]

    def _cb(self, msg, key):
        with self._lock:
            self._poses[key] = msg.pose

    def object_xy(self):
        with self._lock:
            p = self._poses.get("object")
        return None if p is None else (p.position.x, p.position.y)

    def object_top_in_rose_arm(self, arm_frame="rose/arm_link_0", base_frame="rose/base_footprint"):
        """The object's top-face centre in Rose's arm frame: truth poses + Rose's own tf."""
        with self._lock:
            obj, rose = self._poses.get("object"), self._poses.get("rose")
        if obj is None or rose is None:
            return None
        try:
            t = self._tf.lookup_transform(base_frame, arm_frame, rospy.Time(0), rospy.Duration(2.0))
        except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException):
            return None
        tr, q = t.transform.translation, t.transform.rotation
        base_arm = pose_matrix(Pose(position=Point(tr.x, tr.y, tr.z), orientation=q))
        map_arm = pose_matrix(rose) @ base_arm
        top = np.array([obj.position.x, obj.position.y, obj.position.z + self._half_h, 1.0])
        return tuple((np.linalg.inv(map_arm) @ top)[:3])


def lab_config(path=""):
    path = path or os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "lab.yaml")
    with open(path) as f:
        return yaml.safe_load(f)


def run_from_params():
    """Read ~params, run the scenario, return the report."""
    members = [m for m in rospy.get_param("~members", "hawk,eye,rose,signal_light").split(",") if m]
    timeout = float(rospy.get_param("~timeout", 120.0))
    cfg = lab_config(rospy.get_param("~lab_config", ""))
    truth = GroundTruth(cfg["object"]["size"][2]) if rospy.get_param("~report_ground_truth", True) else None
    return scenario.run(cfg, RatsClient(connect_timeout=30.0), CoreMemory(timeout=10.0),
                        ground_truth=truth and truth.object_xy, members=members, timeout=timeout,
                        log=rospy.loginfo, eye_truth=truth and truth.object_top_in_rose_arm)
