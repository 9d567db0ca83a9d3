"""The ROS side of an arm member: driver topics, the clock, tf (rospy; create after init_node).

Private params (defaults; topic names are relative to the robot namespace ``/<~robot>/``):
  ~robot                  robot namespace ("" = the member id, e.g. ``rose``)
  ~arm_command_topic      arm_1/arm_controller/position_command   (brics_actuator/JointPositions)
  ~gripper_command_topic  arm_1/gripper_controller/position_command
  ~joint_states_topic     arm_1/joint_states                      (sensor_msgs/JointState)
  ~local_frame            "" = <robot>/arm_link_0 (the "local" frame of move_to_pose)
  ~tolerance 0.01 rad, ~sum_sq_tolerance 1e-4 rad², ~stall_motion 0.001 rad, ~stall_time 0.5 s,
  ~max_resends 5, ~velocity π/2 rad/s, ~timeout_factor 2, ~timeout_margin 5 s, ~wall_factor 3,
  ~wall_margin 5 s, ~clock_stall 5 s (wall), ~state_timeout 2 s (wall), ~period 0.01 s
                          the arm watcher (rats_youbot.arm.WATCHER_DEFAULTS)
  ~gripper/<key>          the gripper watcher (rats_youbot.arm.GRIPPER_DEFAULTS: tolerance 0.0005 m,
                          stall_time 0.3 s, start_time 1 s, timeout 5 s, holding_min_width 0.002 m, ...)
  ~lock_timeout 1 s, ~safe_lock_timeout 30 s, ~approach_distance 0.04 m, ~approach_step 0.005 m,
  ~feedback_period 0.2 s, ~projection_tolerance 0.001, ~linear_tolerance 0.001 m
                          (rats_youbot.member.MEMBER_DEFAULTS)
  ~<key>                  pickup and place (rats_youbot.pickup.PICKUP_DEFAULTS)
"""
import threading
import time

import rospy
from brics_actuator.msg import JointPositions
from sensor_msgs.msg import JointState

from rats.ros_io.tf import TfLookup
from ros_helpers.params import load_params

from rats_youbot import arm as A
from rats_youbot.member import MEMBER_DEFAULTS
from rats_youbot.ros_io.clock import RosClock, resolve

TOPIC_DEFAULTS = {
    "arm_command_topic": "arm_1/arm_controller/position_command",
    "gripper_command_topic": "arm_1/gripper_controller/position_command",
    "joint_states_topic": "arm_1/joint_states",
}
ARM_IO_DEFAULTS = {
    "robot": "",            # (name) robot namespace; "" = the member id
    "local_frame": "",      # (frame) the arm's "local" frame; "" = <robot>/arm_link_0
}


def read_params(ros, member_id, member_defaults):
    """(robot, member config, watcher config, gripper config, RosArmIO kwargs) from ~params
    (``ros``: rospy, or anything with its ``get_param``); ``member_defaults``: the member's own defaults
    (rats_youbot.member.MEMBER_DEFAULTS)."""
    io = load_params(ARM_IO_DEFAULTS, "~", ros.get_param)
    robot = io["robot"].strip("/") or member_id
    cfg = load_params(member_defaults, "~", ros.get_param)
    wcfg = load_params(A.WATCHER_DEFAULTS, "~", ros.get_param)
    gcfg = load_params(A.GRIPPER_DEFAULTS, "~gripper/", ros.get_param)
    topics = load_params(TOPIC_DEFAULTS, "~", ros.get_param)
    topics["local_frame"] = io["local_frame"] or robot + "/arm_link_0"
    return robot, cfg, wcfg, gcfg, topics


def start_arm(member):
    """An ArmMember's ``start`` on ROS: its ~params, then :class:`RosArmIO` as its ``io``."""
    member.robot, cfg, wcfg, gcfg, topics = read_params(rospy, member.id, MEMBER_DEFAULTS)
    member.config.update(cfg)
    member.watcher_config.update(wcfg)
    member.gripper_config.update(gcfg)
    member.io = RosArmIO(member.robot, **topics)
    member.pickup_config.update(load_params(member.pickup_config, "~", rospy.get_param))
    rospy.loginfo("%s: arm of robot /%s (%s)", member.id, member.robot,
                  ", ".join("%s=%s" % kv for kv in sorted(topics.items())))


class RosArmIO:
    """Publishers for the driver's arm and gripper commands, the newest joint state, tf."""

    def __init__(self, robot, arm_command_topic, gripper_command_topic, joint_states_topic, local_frame):
        self.robot = robot
        self.local_frame = local_frame
        self.clock = RosClock()
        self._lock = threading.Lock()
        self._q = None
        self._f = None
        self.arm_pub = rospy.Publisher(resolve(robot, arm_command_topic), JointPositions, queue_size=10)
        self.grip_pub = rospy.Publisher(resolve(robot, gripper_command_topic), JointPositions, queue_size=10)
        self.sub = rospy.Subscriber(resolve(robot, joint_states_topic), JointState, self._on_state, queue_size=5)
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
            self._tf = TfLookup()
        return self._tf.lookup(target, source, None, timeout)
