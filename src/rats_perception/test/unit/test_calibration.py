"""calibrate_hawk's loop without ROS (rats_perception.calibration.collect): a fake lab places the
object and ray-casts the wall camera's clouds; spots Hawk cannot see are skipped and reported."""
import math

import numpy as np
import pytest

from rats_perception import calibration as cal
from rats_perception import hawk_correction as hc
from rats_perception import synthetic as sy
from rats_perception.hawk import Hawk

from test_members import COLOR, ERASER, HAWK_ROT, HAWK_XYZ, NOISE, PINK, T_of  # the same wall camera and eraser

GREY = (90, 90, 95)
# Rose at her lab.yaml start pose (1.6, 1.2), yaw pi: the base with its plate, the folded arm
ROSE = [sy.Box(1.6, 1.2, math.pi, (0.60, 0.40, 0.15), GREY), sy.Box(1.75, 1.2, 0.0, (0.20, 0.16, 0.40), GREY)]


def T_cam():
    return T_of(HAWK_XYZ, HAWK_ROT)


class FakeLab:
    """place() puts the object somewhere (``where`` maps a commanded spot to where it really
    lands, e.g. pushed away by Rose); the io renders the camera's view of it."""

    def __init__(self, refuse=(), where=None):
        self.refuse, self.where = set(refuse), where or {}
        self.obj, self.stamp, self.started, self.stopped, self.renders = None, 10.0, 0, 0, 0
        self.frame = "hawk_rgb_optical_frame"

    def place(self, x, y, yaw):
        if (x, y) in self.refuse:
            return False, "outside the room"
        x, y = self.where.get((x, y), (x, y))
        self.obj = sy.Box(x, y, yaw, ERASER, PINK)
        return True, "placed"

    def wait(self):
        return self.stamp

    # Hawk's io
    def start(self):
        self.started += 1

    def stop(self):
        self.stopped += 1

    def next_cloud(self, after, timeout):
        self.stamp = max(self.stamp, after) + 0.2
        self.renders += 1
        boxes = ROSE + ([self.obj] if self.obj is not None else [])
        cloud = sy.render(HAWK_XYZ, HAWK_ROT, boxes, noise=NOISE, near=0.8, seed=self.renders)
        return cloud.reshape(-1, 6), self.frame, self.stamp

    def lookup(self, target, source, stamp, timeout):
        assert (target, source) == ("map", self.frame)
        return T_cam()


def test_spots_hawk_cannot_see_are_skipped_and_reported():
    visible = [(2.55, 1.55), (0.9, 1.15), (2.0, 0.75)]
    under_rose, behind_rose = (1.45, 1.15), (1.6, 1.45)   # the lab grid's spot under Rose; one she hides
    pushed = (3.1, 1.15)                                  # lands 0.35 m away (knocked aside)
    spots = visible[:2] + [under_rose, behind_rose] + visible[2:] + [pushed, (4.9, 0.1)]
    lab = FakeLab(refuse={(4.9, 0.1)}, where={pushed: (2.8, 1.3)})
    hawk = Hawk(io=lab, correction=hc.NoCorrection(), config={"max_clouds": 2})  # a second look at most
    lines = []
    commanded, measured, T, skipped = cal.collect(spots, lab.place, lab.wait, hawk, COLOR, ERASER, n_clouds=1,
                                                  log=lines.append)
    assert lab.started == lab.stopped == 1            # subscribed only while calibrating
    assert commanded == visible
    for (x, y), m in zip(commanded, measured):
        assert math.hypot(m[0] - x, m[1] - y) < 0.02  # no bias in this camera: the spot itself
    reasons = {tuple(s["spot"]): s["reason"] for s in skipped}
    assert set(reasons) == {under_rose, behind_rose, pushed, (4.9, 0.1)}
    assert reasons[under_rose].startswith("occluded") and reasons[behind_rose].startswith("occluded")
    assert "not the object placed there" in reasons[pushed]
    assert reasons[(4.9, 0.1)].startswith("refused")
    assert sum("skipped" in l for l in lines) == 4    # each one reported
    assert np.allclose(T, T_cam())
    # what remains fits (the file keeps the skipped spots in info)
    c = hc.Calibration(commanded, measured, hc.floor_axes(T), info={"skipped": skipped})
    assert c.model("tps").correct(np.array(visible[0])) == pytest.approx(visible[0], abs=0.02)


def test_spot_view_out_of_view_and_occlusion_from_depth_alone():
    cloud = sy.render(HAWK_XYZ, HAWK_ROT, ROSE, noise=NOISE, near=0.8, seed=3).reshape(-1, 6)
    assert cal.spot_view(cloud, T_cam(), (2.55, 1.55))[0] == "visible"
    status, detail = cal.spot_view(cloud, T_cam(), (1.45, 1.15))
    assert status == "occluded" and "before the spot" in detail
    assert cal.spot_view(cloud, T_cam(), (0.3, 3.9))[0] == "out of view"      # beyond the 3.5 m range
    assert cal.spot_view(cloud, T_cam(), (2.0, 0.05))[0] == "out of view"     # below the camera: outside the image
    assert cal.spot_view(cloud, T_cam(), (2.0, -3.0))[0] == "out of view"     # behind it
    # a structured (PointCloud2) view gives the same answer
    from rats_perception.synthetic import make_pointcloud2
    import rats_perception as rp
    msg = make_pointcloud2(cloud.reshape(480, 640, 6), "hawk_rgb_optical_frame")
    assert cal.spot_view(rp.pointcloud2_to_array(msg), T_cam(), (1.45, 1.15))[0] == "occluded"


def test_check_measurement():
    assert cal.check_measurement([(1.02, 1.01)] * 3, (1.0, 1.0), 3) is None
    assert "2 of 3" in cal.check_measurement([(1.02, 1.01)] * 2, (1.0, 1.0), 3, clouds=3)
    assert cal.check_measurement([(1.02, 1.01)] * 3, (1.0, 1.0), 3, clouds=4) is None  # one noisy miss
    assert "3 of 7" in cal.check_measurement([(1.02, 1.01)] * 3, (1.0, 1.0), 3, clouds=7)  # mostly unseen
    assert "spread" in cal.check_measurement([(1.02, 1.01), (1.02, 1.01), (1.08, 1.01)], (1.0, 1.0), 3)
    assert "not the object" in cal.check_measurement([(1.3, 1.01)] * 3, (1.0, 1.0), 3)
    assert cal.check_measurement([(1.3, 1.01)] * 3, (1.0, 1.0), 3, max_offset=0.5) is None
    with pytest.raises(ValueError):
        cal.collect([], None, None, Hawk(io=FakeLab(), correction=hc.NoCorrection()), COLOR, ERASER, bogus=1)
