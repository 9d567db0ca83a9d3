"""ROS wiring of the scenario driver (the `tidy_up` node and the smoke test use it)."""
import os
import threading

import rospkg
import rospy
import yaml
from geometry_msgs.msg import PoseStamped

from rats.client import RatsClient
from rats.member_runtime import CoreMemory
from rats_lab import scenario


class GroundTruth:
    """Latest /lab_sim/ground_truth/object (for the report's error column only)."""

    def __init__(self, topic="/lab_sim/ground_truth/object"):
        self._lock = threading.Lock()
        self._xy = None
        self._sub = rospy.Subscriber(topic, PoseStamped, self._cb, queue_size=1)

    def _cb(self, msg):
        with self._lock:
            self._xy = (msg.pose.position.x, msg.pose.position.y)

    def __call__(self):
        with self._lock:
            return self._xy


def lab_config(path=""):
    path = path or os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "lab.yaml")
    with open(path) as f:
        return yaml.safe_load(f)


def run_from_params():
    """Read ~params, run the scenario, return the report."""
    members = [m for m in rospy.get_param("~members", "hawk,eye").split(",") if m]
    timeout = float(rospy.get_param("~timeout", 120.0))
    truth = GroundTruth() if rospy.get_param("~report_ground_truth", True) else None
    return scenario.run(lab_config(rospy.get_param("~lab_config", "")), RatsClient(connect_timeout=30.0),
                        CoreMemory(timeout=10.0), ground_truth=truth, members=members, timeout=timeout,
                        log=rospy.loginfo)
