"""config/lab.yaml keeps the relations of SPEC §2's suggested default lab and carries the keys
the sensors read."""
import colorsys
import math

import numpy as np
import pytest

from youbot_lab_description.urdf import rot_rpy
from lab_sim.world import load_config

CFG = load_config()


def hue_in(h, lo, hi):
    return lo <= h <= hi if lo <= hi else (h >= lo or h <= hi)


def test_room_walls_recesses():
    assert CFG["room"]["size"] == [5.0, 4.0]
    rec = CFG["room"]["recesses"]
    assert [r["x"] for r in rec] == [[1.0, 2.0], [3.0, 4.0]]
    for r in rec:
        assert r["depth"] == pytest.approx(0.15)
        assert r["z"][0] < CFG["laser"]["range_min"] + 0.2 < r["z"][1]   # at laser height (~0.2 m)


def hawk_floor_footprint():
    cam = CFG["cameras"]["hawk"]
    rot, pos = rot_rpy(*cam["rpy"]), np.array(cam["xyz"])
    th, tv = math.tan(math.radians(cam["hfov_deg"] / 2)), math.tan(math.radians(cam["hfov_deg"] / 2)) * 0.75
    pts = []
    for u, v in ((-th, -tv), (th, -tv), (th, tv), (-th, tv)):
        ray = rot @ np.array([u, v, 1.0])
        pts.append(pos + ray * (-pos[2] / ray[2]))
    return np.array(pts)


def test_hawk_pose_and_footprint():
    cam = CFG["cameras"]["hawk"]
    rot = rot_rpy(*cam["rpy"])
    z = rot[:, 2]
    assert math.degrees(math.atan2(-z[2], z[1])) == pytest.approx(62.0, abs=1e-6)
    assert rot[0, 0] == pytest.approx(1.0)                         # image right = +x
    fp = hawk_floor_footprint()
    ys = sorted(fp[:, 1])
    assert ys[0] == pytest.approx(0.3, abs=0.05) and ys[-1] == pytest.approx(2.8, abs=0.05)
    x, y = fp[:, 0], fp[:, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, 1)) - np.dot(y, np.roll(x, 1)))
    # SPEC: "about 5 m^2" (thesis); the full 58 x 45 deg frustum from 2.2 m covers ~7 m^2 of floor
    assert 4.5 < area < 7.5
    for key in ("width", "height", "hfov_deg", "near", "far", "rate_hz"):
        assert key in cam and key in CFG["cameras"]["eye"]
    assert (cam["width"], cam["height"], cam["hfov_deg"], cam["near"], cam["far"]) == (640, 480, 58.0, 0.8, 3.5)


def test_table_outside_hawk_view_and_dummy_higher():
    tb = CFG["table"]
    assert tb["height"] == pytest.approx(0.40)
    assert tb["center"][1] - tb["size"][1] / 2 > hawk_floor_footprint()[:, 1].max()
    dummy = CFG["robots"]["dummy"]["arm_base"]["xyz"]
    assert dummy[2] == pytest.approx(tb["height"]) and dummy[2] > 0.15


def test_rose_faces_east_wall():
    assert CFG["robots"]["rose"]["base"]["yaw"] == pytest.approx(math.pi)


def test_object_and_distractor_colours():
    ob = CFG["object"]
    assert ob["size"] == [0.060, 0.018, 0.012] and ob["mass"] == pytest.approx(0.02)
    lo, hi = ob["hsv_min"], ob["hsv_max"]
    h, s, v = colorsys.rgb_to_hsv(*ob["rgba"][:3])
    assert hue_in(360 * h, lo[0], hi[0]) and lo[1] <= s <= hi[1] and lo[2] <= v <= hi[2]
    assert len(CFG["distractors"]) >= 3
    for d in CFG["distractors"]:
        h, s, v = colorsys.rgb_to_hsv(*d["rgba"][:3])
        assert not hue_in(360 * h, lo[0] - 20, hi[0] + 20), d["name"]
        assert d["hsv"][0] == pytest.approx(360 * h, abs=1)


def test_sensor_and_noise_keys():
    las = CFG["laser"]
    assert (las["fov_deg"], las["steps"], las["range_max"], las["rate_hz"]) == (240.0, 682, 4.0, 10.0)
    for key in ("base", "depth", "laser", "hawk_bias"):
        assert key in CFG["noise"]
    assert CFG["noise"]["laser"]["clip_rel"] == pytest.approx(0.03)
