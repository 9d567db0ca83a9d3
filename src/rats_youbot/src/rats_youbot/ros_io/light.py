"""The ROS side of the signal light (:class:`rats_youbot.light.SignalLightMember`; rospy).

Private params of nodes/signal_light, every one declared (default, unit) in rats_youbot's
config/signal_light.yaml: :data:`rats_youbot.light.LIGHT_DEFAULTS` (``~blink_time``, ``~still_time``,
...) and the driver topics it watches, :data:`LIGHT_TOPIC_DEFAULTS` (``~joint_states_topics``,
``~odom_topics``: a list, or one string of names separated by commas or spaces).
"""
import math
import threading
import time

import rospy
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from ros_helpers import params
from ros_helpers.params import load_params
from ros_helpers.transforms import yaw_of_quat

from rats_youbot import arm as A
from rats_youbot.light import LIGHT_DEFAULTS
from rats_youbot.ros_io.clock import RosClock

# config/signal_light.yaml: the driver topics the light watches (the rest: LIGHT_DEFAULTS)
LIGHT_TOPIC_DEFAULTS = {k: v for k, v in params.declared("rats_youbot", "signal_light").items() if k.endswith("_topics")}


def _topic_list(value):
    """A list of topic names, also from one string of names separated by commas or spaces."""
    return [t for t in value.replace(",", " ").split() if t] if isinstance(value, str) else value


def read_light_params(ros):
    """(light config, [(topic, "joint_states" | "odom")]) from the signal light's ~params
    (``ros``: rospy, or anything with its ``get_param``)."""
    cfg = load_params(LIGHT_DEFAULTS, "~", ros.get_param)
    topics = load_params(LIGHT_TOPIC_DEFAULTS, "~", lambda name, default: _topic_list(ros.get_param(name, default)))
    sources = [(str(t), kind) for key, kind in (("joint_states_topics", "joint_states"), ("odom_topics", "odom"))
               for t in topics[key]]
    return cfg, sources


def start_light(member):
    """SignalLightMember's ``start`` on ROS: its ~params, :class:`RosLightIO` as its ``io``, the light."""
    cfg, sources = read_light_params(rospy)
    member.config.update(cfg)
    member.attach(RosLightIO(sources, period=member.config["period"]))
    rospy.loginfo("%s: watching %s", member.id, ", ".join("%s (%s)" % (t, k) for t, k in sources))


class RosLightIO:
    """The signal light's ROS side: the latched state on ``~state`` (/signal_light/state,
    std_msgs/String), the driver topics it watches, a wall-clock ticker thread."""

    def __init__(self, sources, period=0.02):
        self.sources = list(sources)
        self.period = float(period)
        self.clock = RosClock()
        self.pub = rospy.Publisher("~state", String, queue_size=1, latch=True)
        self._subs = []

    def publish(self, state):
        self.pub.publish(String(data=state))

    def _stamp(self, msg):
        t = msg.header.stamp.to_sec()
        return t if t > 0 else rospy.get_time()

    def start(self, light):
        def on_joints(msg, topic):
            q, f = A.split_joint_state(msg.name, msg.position)
            t = self._stamp(msg)
            if q is not None:
                light.sample(topic + "#arm", t, q, "arm")
            if f is not None:
                light.sample(topic + "#gripper", t, f, "gripper")

        def on_odom(msg, topic):
            p, tw = msg.pose.pose, msg.twist.twist
            light.sample(topic, self._stamp(msg), [p.position.x, p.position.y, yaw_of_quat(p.orientation)], "base")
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
