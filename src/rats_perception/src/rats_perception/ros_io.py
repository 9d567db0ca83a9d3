"""The ROS side of the camera members (rospy, tf2): kept apart so the logic stays testable.

* :class:`CloudSource` — subscribes to a PointCloud2 topic only while an action needs clouds
  (a simulated camera renders only while someone listens), feeding a :class:`CloudSlot`.
* :class:`TfLookup` — ``rats.ros_io.TfLookup``: ``lookup(target, source, stamp_s, timeout)`` → 4x4
  or RatsError(PRECONDITION).
* :class:`RosCameraIO` — both, as the ``io`` object the Hawk and Eye members take.
* :func:`load_params` — ``ros_helpers.params.load_params``: a member's DEFAULTS overridden by its node's
  private params, typed as the defaults.

Every wait is bounded by wall-clock time, so a dead simulator cannot hang an action.
"""
import threading

from rats.ros_io import TfLookup, load_params  # noqa: F401  (the shared tf lookup and ~param loader)

import rats_perception as rp
from rats_perception.common import CloudSlot


class CloudSource:
    def __init__(self, topic, keep_subscribed=False):
        self.topic = topic
        self.keep_subscribed = keep_subscribed
        self.slot = CloudSlot()
        self._sub = None
        self._users = 0
        self._lock = threading.Lock()

    def _cb(self, msg):
        self.slot.put(msg)

    def acquire(self):
        import rospy
        from sensor_msgs.msg import PointCloud2
        with self._lock:
            self._users += 1
            if self._sub is None:
                self.slot.clear()
                self._sub = rospy.Subscriber(self.topic, PointCloud2, self._cb, queue_size=1, buff_size=2 ** 24)

    def release(self):
        with self._lock:
            self._users = max(0, self._users - 1)
            if self._users == 0 and self._sub is not None and not self.keep_subscribed:
                self._sub.unregister()
                self._sub = None

    def now(self):
        import rospy
        return rospy.Time.now().to_sec()


class _HeldCloud:
    """Context manager over a held slot: (array view, frame, stamp) of the cloud, or None."""

    def __init__(self, held):
        self.held = held

    def __enter__(self):
        msg = self.held.__enter__()
        if msg is None:
            return None
        return rp.pointcloud2_to_array(msg), msg.header.frame_id, msg.header.stamp.to_sec()

    def __exit__(self, *exc):
        return self.held.__exit__(*exc)


class RosCameraIO:
    """A camera member's clouds (subscribed only between start() and stop(), unless
    ``keep_subscribed``) and transforms."""

    def __init__(self, topic, keep_subscribed=False):
        self.source = CloudSource(topic, keep_subscribed)
        self.tf = TfLookup()
        if keep_subscribed:
            self.source.acquire()

    def start(self):
        self.source.acquire()

    def stop(self):
        self.source.release()

    def now(self):
        return self.source.now()

    def hold(self, after, timeout):
        """Context manager: (array view, frame, stamp) of the newest cloud, held in the slot
        (None after ``timeout`` s without a cloud stamped at or after ``after``)."""
        return _HeldCloud(self.source.slot.hold(after, timeout))

    def next_cloud(self, after, timeout):
        """(array view, frame, stamp) of the next cloud, or (None, None, None)."""
        with self.hold(after, timeout) as held:
            return held if held is not None else (None, None, None)

    def lookup(self, target, source, stamp, timeout):
        return self.tf.lookup(target, source, stamp, timeout)
