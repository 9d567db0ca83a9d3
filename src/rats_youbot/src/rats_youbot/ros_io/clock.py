"""The motion clock on rospy time and topic names in a robot's namespace (shared by arm, base, light)."""
import rospy

from rats_youbot import arm as A


def resolve(robot, topic):
    """``topic`` inside ``/<robot>/`` unless it is absolute."""
    return topic if topic.startswith("/") else "/%s/%s" % (robot, topic)


class RosClock(A.WallClock):
    """Motion time = rospy time (sim time under /use_sim_time), wall = time.monotonic()."""

    def now(self):
        return rospy.get_time()
