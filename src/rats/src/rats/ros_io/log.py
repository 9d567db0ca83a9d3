"""rospy logging for members and the core (create after ``rospy.init_node``).

* :func:`pin_rosout_param` — rospy's logging independent of the master.
* :class:`RospyLog` — a member's ``log`` (info, warn, error) on rosconsole.
"""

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
