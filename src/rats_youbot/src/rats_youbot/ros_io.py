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
                          stall_time 0.3 s, timeout 5 s, holding_min_width 0.002 m, ...)
  ~lock_timeout 1 s, ~safe_lock_timeout 30 s, ~approach_distance 0.04 m, ~approach_step 0.005 m,
  ~feedback_period 0.2 s, ~projection_tolerance 0.001   (rats_youbot.member.MEMBER_DEFAULTS)
"""
import threading
import time

import numpy as np

from rats_youbot import arm as A

TOPIC_DEFAULTS = {
    "arm_command_topic": "arm_1/arm_controller/position_command",
    "gripper_command_topic": "arm_1/gripper_controller/position_command",
    "joint_states_topic": "arm_1/joint_states",
}


def read_params(rospy, member_id):
    """(robot, member config, watcher config, gripper config, RosArmIO kwargs) from ~params."""
    from rats_youbot.member import MEMBER_DEFAULTS
    robot = str(rospy.get_param("~robot", member_id)).strip("/") or member_id
    cfg = {k: type(v)(rospy.get_param("~" + k, v)) for k, v in MEMBER_DEFAULTS.items()}
    wcfg = {k: type(v)(rospy.get_param("~" + k, v)) for k, v in A.WATCHER_DEFAULTS.items()}
    gcfg = {k: type(v)(rospy.get_param("~gripper/" + k, v)) for k, v in A.GRIPPER_DEFAULTS.items()}
    topics = {k: str(rospy.get_param("~" + k, v)) for k, v in TOPIC_DEFAULTS.items()}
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
        import rospy
        import tf2_ros
        if self._tf is None:
            self._tf_buffer = tf2_ros.Buffer()
            self._tf = tf2_ros.TransformListener(self._tf_buffer)
        t = self._tf_buffer.lookup_transform(target, source, rospy.Time(0), rospy.Duration(timeout))
        tr, r = t.transform.translation, t.transform.rotation
        x, y, z, w = r.x, r.y, r.z, r.w
        T = np.eye(4)
        T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
        T[:3, 3] = [tr.x, tr.y, tr.z]
        return T
