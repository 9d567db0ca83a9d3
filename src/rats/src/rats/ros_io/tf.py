"""The tf lookup of every package's ROS side (tf2; create after ``rospy.init_node``).

:class:`TfLookup` is :class:`ros_helpers.ros_io.TfLookup` whose missing transform is a
``RatsError(PRECONDITION)``: a 4x4, bounded by wall time.
"""
from rats_msgs.error_codes import ErrorCode

from rats.errors import RatsError
from ros_helpers import ros_io


class TfLookup(ros_io.TfLookup):
    """:class:`ros_helpers.ros_io.TfLookup` whose missing transform is ``RatsError(PRECONDITION)``
    (a step that needs a transform fails with a clear code, the member keeps running)."""

    def unavailable(self, message):
        return RatsError(ErrorCode.PRECONDITION, message)
