"""The ROS side of Rose's base (:class:`rats_youbot.rose.RoseMember`; rospy, tf2; create after init_node).

Private params of nodes/rose besides the arm's (:mod:`rats_youbot.ros_io.arm`), every one declared
(default, unit) in rats_youbot's config/rose.yaml; relative topics resolve inside ``/<robot>/``:

  ~map_file, ~map, ~localizer, ~initial_pose, ~laser_offset, ~map_frame, ~odom_frame, ~base_frame,
  ~tf_rate, ~pose_rate, ~transform_tolerance, ~cmd_vel_topic, ~odom_topic, ~scan_topic
                       :data:`BASE_IO_DEFAULTS` (``~map`` a dict overrides ``~map_file``; ``~localizer``
                       fused | thesis - not ``~localization``, that is the namespace below)
  ~base/<key>          rats_youbot.base.BASE_DEFAULTS (tolerance, v_max, gain, ...)
  ~localization/<key>  rats_youbot.localization.LOCALIZATION_DEFAULTS (youbot.launch loads
                       config/rose_calibration.yaml over them)
  ~drive_<key>         drive_to_object and pickup's base correction (rats_youbot.drive_target.DRIVE_DEFAULTS)
"""
import math
import os
import threading
import time

import rospkg
import rospy
import tf2_ros
from geometry_msgs.msg import PoseWithCovarianceStamped, TransformStamped, Twist
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan

from rats import RatsError
from rats.ros_io.tf import TfLookup
from ros_helpers import params
from ros_helpers.params import load_params
from ros_helpers.transforms import yaw_of_quat

from rats_youbot import base as B
from rats_youbot import localization as L
from rats_youbot.base_map import LabMap
from rats_youbot.localization import scan_points
from rats_youbot.ros_io.arm import SHARED_PARAMS, start_arm
from rats_youbot.ros_io.clock import RosClock, resolve

# config/rose.yaml: the base's ROS side - her own parameters but ~drive_<key> (her values of what every
# arm member reads are beside them: rats_youbot.ros_io.arm.SHARED_PARAMS)
BASE_IO_DEFAULTS = {k: v for k, v in params.declared("rats_youbot", "rose").items()
                    if k not in SHARED_PARAMS and not k.startswith("drive_")}


def default_map_file():
    return os.path.join(rospkg.RosPack().get_path("rats_youbot"), "config", "lab_map.yaml")


def read_base_params(ros, robot):
    """Rose's base ~params (the module doc; ``ros``: rospy, or anything with its ``get_param``) →
    {lab_map, map_file, localizer, base (BASE_DEFAULTS), io (RosBaseIO kwargs)}."""
    p = load_params(BASE_IO_DEFAULTS, "~", ros.get_param)
    map_file = p["map_file"] or default_map_file()
    inline = p["map"]       # {} = none
    lab_map = LabMap.from_dict(inline) if inline else LabMap.load(map_file)
    if inline:
        map_file = "~map"
    bcfg = load_params(B.BASE_DEFAULTS, "~base/", ros.get_param)
    lcfg = load_params(L.LOCALIZATION_DEFAULTS, "~localization/", ros.get_param)
    io = {k: p[k] for k in ("cmd_vel_topic", "odom_topic", "scan_topic")}
    io.update(map_frame=p["map_frame"] or lab_map.frame, odom_frame=p["odom_frame"] or robot + "/odom",
              base_frame=p["base_frame"] or robot + "/base_footprint", tf_rate=p["tf_rate"],
              pose_rate=p["pose_rate"], transform_tolerance=p["transform_tolerance"])
    localizer = L.make_localizer(p["localizer"], lab_map, p["laser_offset"], p["initial_pose"] or None, lcfg)
    return {"lab_map": lab_map, "map_file": map_file, "localizer": localizer, "base": bcfg, "io": io}


def start_rose(member):
    """RoseMember's ``start`` on ROS: the arm's (:func:`rats_youbot.ros_io.arm.start_arm`), her
    ``~drive_<key>`` params, then the base: the map, the localizer, :class:`RosBaseIO`."""
    start_arm(member)
    drive = load_params({"drive_" + k: v for k, v in member.drive_config.items()}, "~", rospy.get_param)
    member.drive_config.update({k[len("drive_"):]: v for k, v in drive.items()})
    p = read_base_params(rospy, member.robot)
    member.base_config.update(p["base"])
    member.lab_map, member.localizer = p["lab_map"], p["localizer"]
    member.base_io = RosBaseIO(member.robot, member.localizer, **p["io"])
    member.base_frame = member.base_io.frames[2]
    rospy.loginfo("%s: base of /%s, localization %s, map %s (%s)", member.id, member.robot, member.localizer.source,
                  p["map_file"], ", ".join("%s=%s" % kv for kv in sorted(p["io"].items())))


class RosBaseIO:
    """cmd_vel out; odom and scan into the localizer; map → odom on tf and ~pose out."""

    def __init__(self, robot, localizer, cmd_vel_topic, odom_topic, scan_topic, map_frame, odom_frame,
                 base_frame, tf_rate=20.0, pose_rate=10.0, transform_tolerance=0.1):
        self.loc = localizer
        self.clock = RosClock()
        self.frames = (map_frame, odom_frame, base_frame)
        self.tolerance = float(transform_tolerance)
        self._lock = threading.Lock()
        self._odom = None
        self._laser_frame = None
        self.cmd_pub = rospy.Publisher(resolve(robot, cmd_vel_topic), Twist, queue_size=10)
        self.pose_pub = rospy.Publisher("~pose", PoseWithCovarianceStamped, queue_size=10)
        self.tf_pub = tf2_ros.TransformBroadcaster()
        self._tf = TfLookup()
        self.odom_sub = rospy.Subscriber(resolve(robot, odom_topic), Odometry, self._on_odom, queue_size=20)
        self.scan_sub = rospy.Subscriber(resolve(robot, scan_topic), LaserScan, self._on_scan, queue_size=2)
        self._stop = threading.Event()
        rospy.on_shutdown(self._stop.set)
        self._tf_period, self._pose_every = 1.0 / max(tf_rate, 1.0), max(1, int(round(tf_rate / max(pose_rate, 0.1))))
        threading.Thread(target=self._publish_loop, name="rose_base_tf", daemon=True).start()

    # -- inputs --------------------------------------------------------------------------------
    def _on_odom(self, msg):
        p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        pose = (p.x, p.y, yaw_of_quat(q))
        twist = (tw.linear.x, tw.linear.y, tw.angular.z)
        self.loc.on_odom(msg.header.stamp.to_sec(), pose, twist)
        with self._lock:
            self._odom = (pose, twist, time.monotonic())

    def _laser_offset(self, frame):
        """The laser's pose on the base from tf (robot_state_publisher), once."""
        if self._laser_frame == frame:
            return
        try:
            T = self._tf.lookup(self.frames[2], frame, None, 0.5)
        except RatsError as e:
            rospy.logwarn_throttle(10.0, "rose base: no tf %s -> %s yet (%s); laser offset %s from ~laser_offset"
                                   % (self.frames[2], frame, e.message, self.loc.laser_offset))
            return
        self.loc.laser_offset = (T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0]))
        self._laser_frame = frame

    def _on_scan(self, msg):
        self._laser_offset(msg.header.frame_id)
        pts = scan_points(msg.ranges, msg.angle_min, msg.angle_increment, msg.range_min, msg.range_max)
        try:
            self.loc.on_scan(msg.header.stamp.to_sec(), pts)
        except Exception as e:      # a bad scan must not stop the localization
            rospy.logerr_throttle(5.0, "rose base: scan update failed: %s" % e)

    # -- outputs -------------------------------------------------------------------------------
    def send(self, vx, vy, wz):
        m = Twist()
        m.linear.x, m.linear.y, m.angular.z = float(vx), float(vy), float(wz)
        self.cmd_pub.publish(m)

    def odom(self):
        with self._lock:
            return self._odom

    def _publish_loop(self):
        k, last = 0, None
        while not self._stop.wait(self._tf_period) and not rospy.is_shutdown():
            try:
                now = rospy.Time.now()
                if now == last:   # sim time did not advance (slow or paused simulator): tf2 would
                    continue      # warn TF_REPEATED_DATA for every repeated stamp
                last = now
                x, y, yaw = self.loc.map_to_odom()
                t = TransformStamped()
                t.header.stamp = now + rospy.Duration(self.tolerance)
                t.header.frame_id, t.child_frame_id = self.frames[0], self.frames[1]
                t.transform.translation.x, t.transform.translation.y = x, y
                t.transform.rotation.z, t.transform.rotation.w = math.sin(yaw / 2), math.cos(yaw / 2)
                self.tf_pub.sendTransform(t)
                k += 1
                if k % self._pose_every == 0:
                    self._publish_pose(now)
            except Exception as e:
                if rospy.is_shutdown():
                    return
                rospy.logwarn_throttle(10.0, "rose base: tf/pose publishing: %s" % e)

    def _publish_pose(self, stamp):
        px, py, pyaw = self.loc.pose()
        cov = self.loc.covariance()
        m = PoseWithCovarianceStamped()
        m.header.stamp, m.header.frame_id = stamp, self.frames[0]
        m.pose.pose.position.x, m.pose.pose.position.y = px, py
        m.pose.pose.orientation.z, m.pose.pose.orientation.w = math.sin(pyaw / 2), math.cos(pyaw / 2)
        c = [0.0] * 36
        idx = (0, 1, 5)         # x, y, yaw in the 6×6 (x, y, z, roll, pitch, yaw)
        for i in range(3):
            for j in range(3):
                c[idx[i] * 6 + idx[j]] = float(cov[i][j])
        m.pose.covariance = c
        self.pose_pub.publish(m)

