"""The ``rats`` console's ROS side (rospy, rosgraph): :class:`ConsoleIO`, the I/O of the commands
in :mod:`rats.console`, and :func:`main` (``scripts/rats``)."""
import time

import rosgraph
import rospy
from rats_msgs.error_codes import ErrorCode
from rats_msgs.msg import Heartbeat, MemoryChange
from std_msgs.msg import String

from rats import console, names
from rats.errors import RatsError
from rats.ros_io.client import RatsClient
from rats.ros_io.memory_client import CoreMemory


class ConsoleIO:
    """What the console's commands ask of ROS (see :mod:`rats.console`)."""

    def init(self):
        if not rosgraph.is_master_online():
            raise RatsError(ErrorCode.HARDWARE, "no ROS master at %s" % rosgraph.get_master_uri())
        rospy.init_node("rats_console", anonymous=True, disable_signals=True, log_level=rospy.WARN)

    def client(self):
        return RatsClient(connect_timeout=5.0)

    def memory(self):
        return CoreMemory(timeout=5.0)

    def watch(self, duration, on_progress, on_heartbeat, on_change, started):
        """Subscribe to the progress, heartbeat and memory-change topics, call ``started()``, and
        pass their messages on until ``duration`` s (None: until Ctrl-C or shutdown)."""
        subs = [rospy.Subscriber(names.PROGRESS, String, on_progress),
                rospy.Subscriber(names.HEARTBEAT, Heartbeat, on_heartbeat),
                rospy.Subscriber(names.MEMORY_CHANGES, MemoryChange, on_change)]
        started()
        t0 = time.monotonic()
        try:
            while not rospy.is_shutdown() and (duration is None or time.monotonic() - t0 < duration):
                time.sleep(0.1)
        except KeyboardInterrupt:
            pass
        for s in subs:
            s.unregister()

    def shutdown(self):
        try:
            rospy.signal_shutdown("rats console done")
        except Exception:
            pass


def main(argv=None):
    """``rats`` on ROS: :func:`rats.console.main` with :class:`ConsoleIO`."""
    return console.main(ConsoleIO(), argv)
