"""The ROS side of an arm member: driver topics, the clock, tf (rospy; create after init_node).

Private params, every one declared (default, unit) in rats_youbot's config/:
  ~robot, ~local_frame, ~<driver>_topic   arm_driver.yaml (:data:`ARM_IO_DEFAULTS`): the robot namespace
                          ("" = the member id) the driver topics resolve in, the "local" frame of move_to_pose
  ~<key>                  arm.yaml: the arm watcher (rats_youbot.arm.WATCHER_DEFAULTS)
  ~gripper/<key>          arm.yaml gripper: the gripper watcher (rats_youbot.arm.GRIPPER_DEFAULTS)
  ~<key>                  arm_member.yaml: the member's actions (rats_youbot.member.MEMBER_DEFAULTS)
  ~<key>                  pickup.yaml: pickup and place (rats_youbot.pickup.PICKUP_DEFAULTS)
beside rats' member_runtime.yaml; youbot.launch loads the node's config/<node>.yaml (dummy.yaml,
rose.yaml: its values of these, Rose's own) over them.
"""
import threading
import time

import rospy
from brics_actuator.msg import JointPositions
from sensor_msgs.msg import JointState

from rats.ros_io.member_runtime import RUNTIME_DEFAULTS
from rats.ros_io.tf import TfLookup
from ros_helpers import params
from ros_helpers.params import load_params

from rats_youbot import arm as A
from rats_youbot.member import MEMBER_DEFAULTS
from rats_youbot.pickup import PICKUP_DEFAULTS
from rats_youbot.ros_io.clock import RosClock, resolve

ARM_IO_DEFAULTS = params.declared("rats_youbot", "arm_driver")   # config/arm_driver.yaml: every ~param, its unit
# the ~params every arm member reads (dummy.yaml, rose.yaml set their values of some beside their own)
SHARED_PARAMS = frozenset().union(ARM_IO_DEFAULTS, A.WATCHER_DEFAULTS, MEMBER_DEFAULTS, PICKUP_DEFAULTS,
                                  RUNTIME_DEFAULTS)


def read_params(ros, member_id, member_defaults):
    """(robot, member config, watcher config, gripper config, RosArmIO kwargs) from ~params
    (``ros``: rospy, or anything with its ``get_param``); ``member_defaults``: the member's own defaults
    (rats_youbot.member.MEMBER_DEFAULTS)."""
    topics = load_params(ARM_IO_DEFAULTS, "~", ros.get_param)
    robot = topics.pop("robot").strip("/") or member_id
    topics["local_frame"] = topics["local_frame"] or robot + "/arm_link_0"
    cfg = load_params(member_defaults, "~", ros.get_param)
    wcfg = load_params(A.WATCHER_DEFAULTS, "~", ros.get_param)
    gcfg = load_params(A.GRIPPER_DEFAULTS, "~gripper/", ros.get_param)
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
