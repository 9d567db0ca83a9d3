"""The ROS side of the shared helpers (rospy, tf2; create after ``rospy.init_node``).

* :class:`TfLookup` — the one tf lookup: a 4x4, or :class:`TransformUnavailable`, bounded by wall time.
* :func:`load_params` — :func:`ros_helpers.params.load_params` on rospy's parameter server.
"""
import time

import rospy
import tf2_ros

from ros_helpers import params
from ros_helpers.transforms import msg_matrix


class TransformUnavailable(LookupError):
    """No transform within the wait (or an invalid frame); the message says which and why."""


def load_params(defaults, prefix="~"):
    """``defaults`` with each key overridden by the ROS parameter ``<prefix><key>``, typed as its default."""
    return params.load_params(defaults, prefix, rospy.get_param)


class TfLookup:
    """A tf2 buffer + listener. ``lookup(target, source, stamp_s=None, timeout=2.0)`` → the 4x4
    taking points in ``source`` to ``target`` at ``stamp_s`` (None: the latest).

    The wait is polled against the wall clock (a tf2 timeout runs on ROS time, which stands still
    when the simulator does). A stamped lookup that tf cannot interpolate for half the timeout
    falls back to the latest transform (static or slow transforms). No answer within ``timeout``
    wall seconds: ``unavailable("no transform <source> -> <target> within <t> s: ...")``, by
    default :class:`TransformUnavailable` (a subclass may raise its own error type).
    """

    def __init__(self, cache_s=30.0, poll_s=0.02):
        self.buffer = tf2_ros.Buffer(rospy.Duration(cache_s))
        self.listener = tf2_ros.TransformListener(self.buffer)
        self.poll_s = float(poll_s)

    def unavailable(self, message):
        return TransformUnavailable(message)

    def lookup(self, target, source, stamp_s=None, timeout=2.0):
        timeout = float(timeout)
        stamp = rospy.Time(0) if stamp_s is None else rospy.Time.from_sec(stamp_s)
        deadline = time.monotonic() + timeout
        last = None
        while True:
            try:
                return msg_matrix(self.buffer.lookup_transform(target, source, stamp).transform)
            except (tf2_ros.LookupException, tf2_ros.ConnectivityException, tf2_ros.ExtrapolationException) as e:
                last = e
                if stamp_s is not None and isinstance(e, tf2_ros.ExtrapolationException) and \
                        time.monotonic() > deadline - timeout / 2:
                    stamp = rospy.Time(0)  # static or slow transforms: fall back to the latest
            except tf2_ros.TransformException as e:     # e.g. an invalid frame name: no use waiting
                raise self.unavailable("no transform %s -> %s: %s" % (source, target, e))
            if time.monotonic() >= deadline:
                raise self.unavailable("no transform %s -> %s within %.1f s: %s" % (source, target, timeout, last))
            time.sleep(self.poll_s)
