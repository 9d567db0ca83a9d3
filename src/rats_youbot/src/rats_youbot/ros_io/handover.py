"""The ROS side of the youBot handover step in rats_core (:mod:`rats_youbot.handover_core`):
the core's private ``~handover/<key>`` params (:data:`rats_youbot.handover.HANDOVER_DEFAULTS`)
and rosconsole as the step's log."""
import rospy

from rats import RatsError
from rats_msgs.error_codes import ErrorCode
from ros_helpers.params import load_params

from rats_youbot.handover import HANDOVER_DEFAULTS

PREFIX = "~handover/"


def core_config():
    """HANDOVER_DEFAULTS overridden by the core's ``~handover/<key>`` params, typed by them; read
    at each handover, so ``rosparam set`` takes effect ({} before init_node)."""
    if not rospy.core.is_initialized():
        return {}
    try:
        return load_params(HANDOVER_DEFAULTS, PREFIX, rospy.get_param)
    except ValueError as e:     # a parameter of the wrong type: no handover on it
        raise RatsError(ErrorCode.SCHEMA, "handover: %s" % e)
    except Exception as e:  # noqa: BLE001 - the master unreachable right now: the defaults, as before
        rospy.logwarn("handover: the core's %s<key> params not read (%s); the defaults apply" % (PREFIX, e))
        return {}


def rosconsole(level, msg):
    """The step's ``log(level, msg)`` on rosconsole (level: info | warn | error)."""
    {"info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}.get(level, rospy.loginfo)(msg)
