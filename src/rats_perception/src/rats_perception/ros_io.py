"""The ROS side of the camera members (rospy, tf2): kept apart so the logic stays testable.

* :class:`CloudSource` — subscribes to a PointCloud2 topic only while an action needs clouds
  (a simulated camera renders only while someone listens), feeding a :class:`CloudSlot`.
* :class:`TfLookup` — ``rats.ros_io.tf.TfLookup``: ``lookup(target, source, stamp_s, timeout)`` → 4x4
  or RatsError(PRECONDITION).
* :class:`RosCameraIO` — both, as the ``io`` object the Hawk and Eye members take.
* :class:`RosHawk`, :class:`RosEye` — the members as their nodes run them: on start (after
  ``init_node``) their DEFAULTS overridden by the node's private params, the camera io, and
  Hawk's calibration.

Every wait is bounded by wall-clock time, so a dead simulator cannot hang an action.
"""
import threading

from ros_helpers.ros_io import load_params

from rats.ros_io.tf import TfLookup

import rats_perception as rp
from rats_perception.common import CloudSlot
from rats_perception.eye import Eye
from rats_perception.hawk import Hawk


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


class RosHawk(Hawk):
    """Hawk as ``nodes/hawk`` runs it (``run_member(RosHawk)``)."""

    def __init__(self):
        super().__init__(load_calibration=False)

    def on_start(self):
        """After init_node: ~params, the calibration and the camera io, so tf is listening before
        the first goal."""
        self.config.update(load_params(self.config))
        self.load_calibration(self.log.info, self.log.warn)
        self._io = RosCameraIO(self.config["cloud_topic"])


class RosEye(Eye):
    """Eye as ``nodes/eye`` runs it (``run_member(RosEye)``)."""

    def on_start(self):
        """After init_node: ~params and the camera io, so tf is listening before the first goal
        (and, with keep_subscribed, the receiver is running)."""
        self.config.update(load_params(self.config))
        self._io = RosCameraIO(self.config["cloud_topic"], bool(self.config["keep_subscribed"]))
