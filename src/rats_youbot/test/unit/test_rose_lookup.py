"""RoseMember.lookup: map poses of her arm from the localizer's estimate now, not from tf's map ->
odom, which lags a correction (issue 17 finding d)."""
import math

import numpy as np
import pytest

from rats_youbot.base_map import LabMap
from rats_youbot.handover_actions import ArmBase
from rats_youbot.rose import RoseMember, base_matrix
from rats_youbot.testing import FakeArm, FakeClock

MOUNT = np.array([[1.0, 0.0, 0.0, 0.143], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.096], [0.0, 0.0, 0.0, 1.0]])


class Estimate:
    source = "thesis"

    def __init__(self, pose):
        self.p = pose

    def pose(self):
        return self.p


def rose(estimate, stale_tf):
    io = FakeArm(FakeClock()).io()
    io.local_frame = "rose/arm_link_0"
    io.transforms[("rose/base_footprint", "rose/arm_link_0")] = MOUNT
    io.transforms[("map", "rose/arm_link_0")] = stale_tf           # what tf would still give
    io.transforms[("rose/gripper", "rose/arm_link_0")] = np.eye(4)
    return RoseMember("rose", io=io, localizer=estimate, lab_map=LabMap((5.0, 4.0)), base_frame="rose/base_footprint",
                      config={"require_light": False})


def test_map_pose_of_the_arm_follows_the_estimate_not_a_stale_tf():
    est = Estimate((1.6, 1.2, math.pi))
    stale = base_matrix(1.6, 1.37, math.pi) @ MOUNT                  # tf 17 cm behind a correction
    m = rose(est, stale)
    T = m.lookup("map", "rose/arm_link_0")
    assert np.allclose(T, base_matrix(1.6, 1.2, math.pi) @ MOUNT)
    assert np.allclose(m.lookup("rose/arm_link_0", "map"), np.linalg.inv(T))
    est.p = (2.0, 1.5, math.pi - 0.1)                                # the estimate moves: so does the answer
    assert np.allclose(m.lookup("map", "rose/arm_link_0"), base_matrix(2.0, 1.5, math.pi - 0.1) @ MOUNT)
    res = ArmBase(m).execute(type("Ctx", (), {"params": {"frame": "map"}})())
    assert np.allclose(res["pose"], base_matrix(2.0, 1.5, math.pi - 0.1) @ MOUNT, atol=1e-6)


def test_other_frames_and_a_rose_without_base_go_to_tf():
    m = rose(Estimate((1.6, 1.2, math.pi)), np.eye(4))
    assert np.allclose(m.lookup("rose/gripper", "rose/arm_link_0"), np.eye(4))
    m.base_frame = None                                               # no base frame known: tf as before
    assert np.allclose(m.lookup("map", "rose/arm_link_0"), np.eye(4))
    with pytest.raises(LookupError):
        m.lookup("map", "rose/unknown")
