"""The ROS side of an arm member: driver topics, the clock, tf (rospy; create after init_node).

Private params (defaults; topic names are relative to the robot namespace ``/<~robot>/``):
  ~robot                  robot namespace (default: the member id, e.g. ``rose``)
  ~arm_command_topic      arm_1/arm_controller/position_command   (brics_actuator/JointPositions)
  ~gripper_command_topic  arm_1/gripper_controller/position_command
  ~joint_states_topic     arm_1/joint_states                      (sensor_msgs/JointState)
  ~local_frame            <robot>/arm_link_0 (the "local" frame of move_to_pose)
  ~tolerance 0.01 rad, ~sum_sq_tolerance 1e-4 rad², ~stall_motion 0.001 rad, ~stall_time 0.5 s,
  ~max_resends 5, ~velocity π/2 rad/s, ~timeout_factor 2, ~timeout_margin 5 s, ~wall_factor 3,
  ~wall_margin 5 s, ~clock_stall 5 s (wall), ~state_timeout 2 s (wall), ~period 0.01 s
                          the arm watcher (rats_youbot.arm.WATCHER_DEFAULTS)
  ~gripper/<key>          the gripper watcher (rats_youbot.arm.GRIPPER_DEFAULTS: tolerance 0.0005 m,
                          stall_time 0.3 s, start_time 1 s, timeout 5 s, holding_min_width 0.002 m, ...)
  ~lock_timeout 1 s, ~safe_lock_timeout 30 s, ~approach_distance 0.04 m, ~approach_step 0.005 m,
  ~feedback_period 0.2 s, ~projection_tolerance 0.001, ~linear_tolerance 0.001 m
                          (rats_youbot.member.MEMBER_DEFAULTS)
"""
import math
import threading
import time

from rats import RatsError
from ros_helpers.params import load_params
from rats.ros_io.tf import TfLookup
from ros_helpers.transforms import yaw_of_quat as yaw_of_quaternion  # noqa: F401  (callers import it here)

from rats_youbot import arm as A

TOPIC_DEFAULTS = {
    "arm_command_topic": "arm_1/arm_controller/position_command",
    "gripper_command_topic": "arm_1/gripper_controller/position_command",
    "joint_states_topic": "arm_1/joint_states",
}


def read_params(rospy, member_id, member_defaults):
    """(robot, member config, watcher config, gripper config, RosArmIO kwargs) from ~params;
    ``member_defaults``: the member's own defaults (rats_youbot.member.MEMBER_DEFAULTS)."""
    robot = str(rospy.get_param("~robot", member_id)).strip("/") or member_id
    cfg = load_params(member_defaults, "~", rospy.get_param)
    wcfg = load_params(A.WATCHER_DEFAULTS, "~", rospy.get_param)
    gcfg = load_params(A.GRIPPER_DEFAULTS, "~gripper/", rospy.get_param)
    topics = load_params(TOPIC_DEFAULTS, "~", rospy.get_param)
    topics["local_frame"] = str(rospy.get_param("~local_frame", robot + "/arm_link_0"))
    return robot, cfg, wcfg, gcfg, topics


def _resolve(robot, topic):
    return topic if topic.startswith("/") else "/%s/%s" % (robot, topic)


class RosClock:
    """Motion time = rospy time (sim time under /use_sim_time), wall = time.monotonic()."""

    def __init__(self, rospy):
        self._rospy = rospy

    def now(self):
        return self._rospy.get_time()

    def wall(self):
        return time.monotonic()

    def sleep(self, seconds):
        time.sleep(seconds)


class RosArmIO:
    """Publishers for the driver's arm and gripper commands, the newest joint state, tf."""

    def __init__(self, robot, arm_command_topic, gripper_command_topic, joint_states_topic, local_frame):
        import rospy
        from brics_actuator.msg import JointPositions
        from sensor_msgs.msg import JointState
        self._rospy = rospy
        self.robot = robot
        self.local_frame = local_frame
        self.clock = RosClock(rospy)
        self._lock = threading.Lock()
        self._q = None
        self._f = None
        self.arm_pub = rospy.Publisher(_resolve(robot, arm_command_topic), JointPositions, queue_size=10)
        self.grip_pub = rospy.Publisher(_resolve(robot, gripper_command_topic), JointPositions, queue_size=10)
        self.sub = rospy.Subscriber(_resolve(robot, joint_states_topic), JointState, self._on_state, queue_size=5)
        self._tf = None

    def _on_state(self, msg):
        q, f = A.split_joint_state(msg.name, msg.position)
        now = time.monotonic()
        with self._lock:
            if q is not None:
                self._q = (q, now)
            if f is not None:
                self._f = (f, now)

    def joints(self):
        with self._lock:
            return self._q

    def fingers(self):
        with self._lock:
            return self._f

    def send_arm(self, q):
        self.arm_pub.publish(A.arm_command(q))

    def send_gripper(self, left, right):
        self.grip_pub.publish(A.gripper_command(left, right))

    def lookup(self, target, source, timeout):
        """The latest 4x4 ``source`` -> ``target`` (rats.ros_io.tf.TfLookup: RatsError(PRECONDITION)
        after ``timeout`` wall seconds without one)."""
        if self._tf is None:
            from rats.ros_io.tf import TfLookup
            self._tf = TfLookup()
        return self._tf.lookup(target, source, None, timeout)


# ---- Rose's base (rats_youbot.rose) ------------------------------------------------------------
BASE_TOPIC_DEFAULTS = {
    "cmd_vel_topic": "cmd_vel",     # geometry_msgs/Twist (base frame)
    "odom_topic": "odom",           # nav_msgs/Odometry
    "scan_topic": "scan",           # sensor_msgs/LaserScan
}


def default_map_file():
    import os
    import rospkg
    return os.path.join(rospkg.RosPack().get_path("rats_youbot"), "config", "lab_map.yaml")


def read_base_params(rospy, robot):
    """Rose's base ~params (all optional; relative topics resolve inside ``/<robot>/``):

      ~map_file            lab map yaml (rats_youbot/config/lab_map.yaml); ~map (a dict) overrides it
      ~localization        fused | thesis (fused)
      ~initial_pose        [x, y, yaw] where odometry starts (the map's rose/start)
      ~laser_offset        [x, y, yaw] of the laser on the base if tf has none ([0.28, 0, 0])
      ~map_frame, ~odom_frame, ~base_frame   map, <robot>/odom, <robot>/base_footprint
      ~cmd_vel_topic, ~odom_topic, ~scan_topic   cmd_vel, odom, scan
      ~tf_rate             Hz of map → odom on tf (20); ~pose_rate Hz of ~pose (10)
      ~transform_tolerance s the map → odom stamp is post-dated (0.1, as amcl)
      ~base/<key>          rats_youbot.base.BASE_DEFAULTS (tolerance, v_max, gain, ...)
      ~localization/<key>  rats_youbot.localization.LOCALIZATION_DEFAULTS
    """
    from rats_youbot import base as B
    from rats_youbot import localization as L
    from rats_youbot.base_map import LabMap
    map_file = str(rospy.get_param("~map_file", "") or default_map_file())
    inline = rospy.get_param("~map", None)
    lab_map = LabMap.from_dict(inline) if isinstance(inline, dict) else LabMap.load(map_file)
    if isinstance(inline, dict):
        map_file = "~map"
    kind = str(rospy.get_param("~localization", "fused"))
    initial = rospy.get_param("~initial_pose", None)
    laser_offset = [float(v) for v in rospy.get_param("~laser_offset", [0.28, 0.0, 0.0])]
    bcfg = load_params(B.BASE_DEFAULTS, "~base/", rospy.get_param)
    lcfg = load_params(L.LOCALIZATION_DEFAULTS, "~localization/", rospy.get_param)
    io = load_params(BASE_TOPIC_DEFAULTS, "~", rospy.get_param)
    io.update(map_frame=str(rospy.get_param("~map_frame", lab_map.frame)),
              odom_frame=str(rospy.get_param("~odom_frame", robot + "/odom")),
              base_frame=str(rospy.get_param("~base_frame", robot + "/base_footprint")),
              tf_rate=float(rospy.get_param("~tf_rate", 20.0)),
              pose_rate=float(rospy.get_param("~pose_rate", 10.0)),
              transform_tolerance=float(rospy.get_param("~transform_tolerance", 0.1)))
    localizer = L.make_localizer(kind, lab_map, laser_offset, initial, lcfg)
    return {"lab_map": lab_map, "map_file": map_file, "localizer": localizer, "base": bcfg, "io": io}


class RosBaseIO:
    """cmd_vel out; odom and scan into the localizer; map → odom on tf and ~pose out."""

    def __init__(self, robot, localizer, cmd_vel_topic, odom_topic, scan_topic, map_frame, odom_frame,
                 base_frame, tf_rate=20.0, pose_rate=10.0, transform_tolerance=0.1):
        import rospy
        import tf2_ros
        from geometry_msgs.msg import PoseWithCovarianceStamped, Twist
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import LaserScan
        self._rospy = rospy
        self._Twist = Twist
        self.loc = localizer
        self.clock = RosClock(rospy)
        self.frames = (map_frame, odom_frame, base_frame)
        self.tolerance = float(transform_tolerance)
        self._lock = threading.Lock()
        self._odom = None
        self._laser_frame = None
        self.cmd_pub = rospy.Publisher(_resolve(robot, cmd_vel_topic), Twist, queue_size=10)
        self.pose_pub = rospy.Publisher("~pose", PoseWithCovarianceStamped, queue_size=10)
        self._PoseMsg = PoseWithCovarianceStamped
        self.tf_pub = tf2_ros.TransformBroadcaster()
        self._tf = TfLookup()
        self.odom_sub = rospy.Subscriber(_resolve(robot, odom_topic), Odometry, self._on_odom, queue_size=20)
        self.scan_sub = rospy.Subscriber(_resolve(robot, scan_topic), LaserScan, self._on_scan, queue_size=2)
        self._stop = threading.Event()
        rospy.on_shutdown(self._stop.set)
        self._tf_period, self._pose_every = 1.0 / max(tf_rate, 1.0), max(1, int(round(tf_rate / max(pose_rate, 0.1))))
        threading.Thread(target=self._publish_loop, name="rose_base_tf", daemon=True).start()

    # -- inputs --------------------------------------------------------------------------------
    def _on_odom(self, msg):
        p, q, tw = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
        pose = (p.x, p.y, yaw_of_quaternion(q))
        twist = (tw.linear.x, tw.linear.y, tw.angular.z)
        self.loc.on_odom(msg.header.stamp.to_sec(), pose, twist)
        with self._lock:
            self._odom = (pose, twist, time.monotonic())

    def _laser_offset(self, frame):
        """The laser's pose on the base from tf (robot_state_publisher), once."""
        if self._laser_frame == frame:
            return
        import rospy
        try:
            T = self._tf.lookup(self.frames[2], frame, None, 0.5)
        except RatsError as e:
            rospy.logwarn_throttle(10.0, "rose base: no tf %s -> %s yet (%s); laser offset %s from ~laser_offset"
                                   % (self.frames[2], frame, e.message, self.loc.laser_offset))
            return
        self.loc.laser_offset = (T[0, 3], T[1, 3], math.atan2(T[1, 0], T[0, 0]))
        self._laser_frame = frame

    def _on_scan(self, msg):
        from rats_youbot.localization import scan_points
        self._laser_offset(msg.header.frame_id)
        pts = scan_points(msg.ranges, msg.angle_min, msg.angle_increment, msg.range_min, msg.range_max)
        try:
            self.loc.on_scan(msg.header.stamp.to_sec(), pts)
        except Exception as e:      # a bad scan must not stop the localization
            self._rospy.logerr_throttle(5.0, "rose base: scan update failed: %s" % e)

    # -- outputs -------------------------------------------------------------------------------
    def send(self, vx, vy, wz):
        m = self._Twist()
        m.linear.x, m.linear.y, m.angular.z = float(vx), float(vy), float(wz)
        self.cmd_pub.publish(m)

    def odom(self):
        with self._lock:
            return self._odom

    def _publish_loop(self):
        from geometry_msgs.msg import TransformStamped
        rospy = self._rospy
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
        m = self._PoseMsg()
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


# ---- the signal light (rats_youbot.light) ------------------------------------------------------
LIGHT_TOPIC_DEFAULTS = {
    "joint_states_topics": ["/dummy/arm_1/joint_states", "/rose/arm_1/joint_states"],
    "odom_topics": ["/rose/odom"],
}


def read_light_params(rospy):
    """(light config, [(topic, "joint_states" | "odom")]) from the signal light's ~params."""
    from rats_youbot.light import LIGHT_DEFAULTS
    cfg = load_params(LIGHT_DEFAULTS, "~", rospy.get_param)
    sources = []
    for key, kind in (("joint_states_topics", "joint_states"), ("odom_topics", "odom")):
        topics = rospy.get_param("~" + key, LIGHT_TOPIC_DEFAULTS[key])
        if isinstance(topics, str):
            topics = [t for t in topics.replace(",", " ").split() if t]
        sources += [(str(t), kind) for t in topics]
    return cfg, sources


class RosLightIO:
    """The signal light's ROS side: the latched state on ``~state`` (/signal_light/state,
    std_msgs/String), the driver topics it watches, a wall-clock ticker thread."""

    def __init__(self, rospy, sources, period=0.02):
        from std_msgs.msg import String
        self._rospy = rospy
        self._String = String
        self.sources = list(sources)
        self.period = float(period)
        self.clock = RosClock(rospy)
        self.pub = rospy.Publisher("~state", String, queue_size=1, latch=True)
        self._subs = []

    def publish(self, state):
        self.pub.publish(self._String(data=state))

    def _stamp(self, msg):
        t = msg.header.stamp.to_sec()
        return t if t > 0 else self._rospy.get_time()

    def start(self, light):
        from nav_msgs.msg import Odometry
        from sensor_msgs.msg import JointState
        rospy = self._rospy

        def on_joints(msg, topic):
            q, f = A.split_joint_state(msg.name, msg.position)
            t = self._stamp(msg)
            if q is not None:
                light.sample(topic + "#arm", t, q, "arm")
            if f is not None:
                light.sample(topic + "#gripper", t, f, "gripper")

        def on_odom(msg, topic):
            p, tw = msg.pose.pose, msg.twist.twist
            light.sample(topic, self._stamp(msg), [p.position.x, p.position.y, yaw_of_quaternion(p.orientation)], "base")
            speed = max(math.hypot(tw.linear.x, tw.linear.y), abs(tw.angular.z))
            if speed > light.threshold_for("base"):
                light.motion(topic)

        for topic, kind in self.sources:
            cb, typ = (on_joints, JointState) if kind == "joint_states" else (on_odom, Odometry)
            self._subs.append(rospy.Subscriber(topic, typ, cb, callback_args=topic, queue_size=20))

        def ticker():
            while not rospy.is_shutdown():
                try:
                    light.tick()
                except rospy.ROSException:
                    return
                time.sleep(self.period)
        threading.Thread(target=ticker, name="signal-light-tick", daemon=True).start()
