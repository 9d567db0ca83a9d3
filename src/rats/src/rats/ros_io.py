"""ROS helpers every package's ROS side shares (rospy, tf2; create after ``rospy.init_node``).

* :class:`TfLookup` — the one tf lookup: a 4x4 or ``RatsError(PRECONDITION)``, bounded by wall time.
* :func:`load_params` — the one typed ``~param`` loader (:mod:`rats.params`).
* :func:`pin_rosout_param`, :class:`RospyLog` — rospy logging for members and the core.
"""
import time

from rats_msgs.error_codes import ErrorCode

from rats.errors import RatsError
from rats.params import load_params  # noqa: F401  (re-exported: nodes import it from here)


class TfLookup:
    """A tf2 buffer + listener. ``lookup(target, source, stamp_s=None, timeout=2.0)`` → the 4x4
    taking points in ``source`` to ``target`` at ``stamp_s`` (None: the latest).

    The wait is polled against the wall clock (a tf2 timeout runs on ROS time, which stands still
    when the simulator does). A stamped lookup that tf cannot interpolate for half the timeout
    falls back to the latest transform (static or slow transforms). No answer within ``timeout``
    wall seconds: ``RatsError(PRECONDITION, "no transform <source> -> <target> within <t> s: ...")``.
    """

    def __init__(self, cache_s=30.0, poll_s=0.02):
        import rospy
        import tf2_ros
        self._tf2 = tf2_ros
        self.buffer = tf2_ros.Buffer(rospy.Duration(cache_s))
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.poll_s = float(poll_s)

    def lookup(self, target, source, stamp_s=None, timeout=2.0):
        import rospy

        from rats.transforms import msg_matrix   # scipy: imported by the first lookup, not by every node
        tf2 = self._tf2
        timeout = float(timeout)
        stamp = rospy.Time(0) if stamp_s is None else rospy.Time.from_sec(stamp_s)
        deadline = time.monotonic() + timeout
        last = None
        while True:
            try:
                return msg_matrix(self.buffer.lookup_transform(target, source, stamp).transform)
            except (tf2.LookupException, tf2.ConnectivityException, tf2.ExtrapolationException) as e:
                last = e
                if stamp_s is not None and isinstance(e, tf2.ExtrapolationException) and \
                        time.monotonic() > deadline - timeout / 2:
                    stamp = rospy.Time(0)  # static or slow transforms: fall back to the latest
            except tf2.TransformException as e:     # e.g. an invalid frame name: no use waiting
                raise RatsError(ErrorCode.PRECONDITION, "no transform %s -> %s: %s" % (source, target, e))
            if time.monotonic() >= deadline:
                raise RatsError(ErrorCode.PRECONDITION, "no transform %s -> %s within %.1f s: %s"
                                % (source, target, timeout, last))
            time.sleep(self.poll_s)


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
