"""ROS helpers every package's ROS side shares (rospy, tf2; create after ``rospy.init_node``).

* :class:`TfLookup` — the one tf lookup (:class:`ros_helpers.ros_io.TfLookup`): a 4x4 or
  ``RatsError(PRECONDITION)``, bounded by wall time.
* :func:`pin_rosout_param`, :class:`RospyLog` — rospy logging for members and the core.
"""
from rats_msgs.error_codes import ErrorCode

from rats.errors import RatsError
from ros_helpers import ros_io


class TfLookup(ros_io.TfLookup):
    """:class:`ros_helpers.ros_io.TfLookup` whose missing transform is ``RatsError(PRECONDITION)``
    (a step that needs a transform fails with a clear code, the member keeps running)."""

    def unavailable(self, message):
        return RatsError(ErrorCode.PRECONDITION, message)


ROSOUT_TOPICS_PARAM = "/rosout_disable_topics_generation"


def pin_rosout_param(rospy):
    """Make rospy's logging independent of the master. Every rospy log call reads
    ``/rosout_disable_topics_generation`` with ``get_param_cached``, and rospy caches no *missing*
    parameter: each log line then is an XML-RPC call to the master without a timeout, which hangs
    the logging thread for good when the link to the master dies (seen: a member cut from the lab
    host froze in its "safe state" log line until the link came back). Setting the parameter to its
    default (false) once makes it cached. Call after init_node."""
    try:
        if not rospy.has_param(ROSOUT_TOPICS_PARAM):
            rospy.set_param(ROSOUT_TOPICS_PARAM, False)
        rospy.get_param_cached(ROSOUT_TOPICS_PARAM, False)
    except Exception:   # no master right now: logging still works, only without this guard
        pass


class RospyLog:
    """A member's ``log`` (info, warn, error) on rosconsole."""

    def __init__(self, rospy):
        self.info, self.warn, self.error = rospy.loginfo, rospy.logwarn, rospy.logerr
