"""Helpers for tests and benches that talk to a running lab_sim through its driver topics (a
rospy node must be initialised). Every wait is bounded in wall time."""
import threading

import rospy
from brics_actuator.msg import JointPositions, JointValue, JointVelocities
from geometry_msgs.msg import PoseStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Empty

from ros_helpers.processes import wait_until


ARM_JOINTS = ["arm_joint_%d" % i for i in range(1, 6)]
FINGERS = ["gripper_finger_joint_l", "gripper_finger_joint_r"]


def rose_arm_base_from_truth(pose):
    """rose/arm_link_0 in map (4x4) from Rose's ground-truth base pose and the URDF mount (tests only)."""
    import math

    import numpy as np

    from youbot_lab_description import urdf
    yaw = 2 * math.atan2(pose.orientation.z, pose.orientation.w)
    t = np.eye(4)
    t[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
    t[:3, 3] = (pose.position.x + math.cos(yaw) * urdf.ARM_MOUNT_X,
                pose.position.y + math.sin(yaw) * urdf.ARM_MOUNT_X, urdf.PLATE_TOP)
    return t


class Latest:
    """Keeps the newest message of a topic (and a list of all if keep_all)."""

    def __init__(self, topic, msg_type, keep_all=False):
        self.msg, self.all, self._lock = None, [], threading.Lock()
        self.keep_all = keep_all
        self.sub = rospy.Subscriber(topic, msg_type, self._cb, queue_size=50)

    def _cb(self, m):
        with self._lock:
            self.msg = m
            if self.keep_all:
                self.all.append(m)

    def get(self, timeout=10.0):
        wait_until(lambda: self.msg is not None, timeout)
        return self.msg


class LabClient:
    """Publishers and watchers for one robot namespace ('dummy' or 'rose')."""

    def __init__(self, robot):
        ns = "/" + robot + "/"
        self.robot = robot
        self.arm_pub = rospy.Publisher(ns + "arm_1/arm_controller/position_command", JointPositions,
                                       queue_size=10)
        self.vel_pub = rospy.Publisher(ns + "arm_1/arm_controller/velocity_command", JointVelocities,
                                       queue_size=10)
        self.grip_pub = rospy.Publisher(ns + "arm_1/gripper_controller/position_command", JointPositions,
                                        queue_size=10)
        self.js = Latest(ns + "joint_states", JointState)
        self.rejected = Latest(ns + "lab_sim/rejected", String, keep_all=True)
        self.truth = Latest("/lab_sim/ground_truth/" + robot, PoseStamped)
        if robot == "rose":
            self.cmd_vel = rospy.Publisher(ns + "cmd_vel", Twist, queue_size=10)
            self.odom = Latest(ns + "odom", Odometry)
            self.contact = Latest(ns + "lab_sim/contact", String, keep_all=True)

    def connected(self, timeout=10.0):
        pubs = [self.arm_pub, self.vel_pub, self.grip_pub] + ([self.cmd_vel] if self.robot == "rose" else [])
        return wait_until(lambda: all(p.get_num_connections() > 0 for p in pubs)
                          and self.js.msg is not None, timeout)

    def joints(self):
        m = self.js.get()
        return dict(zip(m.name, m.position))

    def arm(self, values, unit="rad"):
        self.arm_pub.publish(JointPositions(positions=[JointValue(timeStamp=rospy.Time(0), joint_uri=n,
                                                                  unit=unit, value=float(v))
                                                       for n, v in values.items()]))

    def arm_velocity(self, values, unit="s^-1 rad"):
        self.vel_pub.publish(JointVelocities(velocities=[JointValue(joint_uri=n, unit=unit, value=float(v))
                                                         for n, v in values.items()]))

    def gripper(self, left, right=None, unit="m"):
        right = left if right is None else right
        self.grip_pub.publish(JointPositions(positions=[
            JointValue(joint_uri=FINGERS[0], unit=unit, value=float(left)),
            JointValue(joint_uri=FINGERS[1], unit=unit, value=float(right))]))

    def reached(self, values, tol=0.01):
        j = self.joints()
        return all(abs(j[n] - v) <= tol for n, v in values.items())

    def move_arm(self, values, timeout=15.0, tol=0.01):
        """Send a position command and wait until joint_states are within tol (True) or timeout."""
        self.arm(values)
        return wait_until(lambda: self.reached(values, tol), timeout)

    def drive(self, vx, vy, wz):
        self.cmd_vel.publish(Twist(linear=type(Twist().linear)(vx, vy, 0.0),
                                   angular=type(Twist().angular)(0.0, 0.0, wz)))


class SimClock:
    """/clock watcher: sim-time waits with a wall-clock bound."""

    def __init__(self):
        self.t = None
        self.sub = rospy.Subscriber("/clock", Clock, self._cb, queue_size=10)

    def _cb(self, m):
        self.t = m.clock.to_sec()

    def now(self, timeout=10.0):
        wait_until(lambda: self.t is not None, timeout)
        return self.t

    def sleep(self, seconds, wall_timeout=None):
        start = self.now()
        bound = wall_timeout if wall_timeout is not None else 10.0 + 5.0 * seconds
        return wait_until(lambda: self.t is not None and self.t - start >= seconds, bound, period=0.002)


def connect_lab(node_name, robots=("dummy", "rose"), timeout=60.0):
    """Start the rospy node ``node_name``, wait for lab_sim and connect one LabClient per robot:
    (SimClock, {robot: LabClient})."""
    rospy.init_node(node_name)
    clock = SimClock()
    rospy.wait_for_service("/lab_sim/reset", timeout)
    clients = {r: LabClient(r) for r in robots}
    for c in clients.values():
        assert c.connected(30), c.robot
    return clock, clients


def call_empty(robot, name, timeout=10.0):
    """Call the std_srvs/Empty service /<robot>/<name> of a driver (rospy.ServiceException if it fails)."""
    rospy.wait_for_service("/%s/%s" % (robot, name), timeout)
    return rospy.ServiceProxy("/%s/%s" % (robot, name), Empty)()
