"""The signal light's lamp (lab_sim.lamp): on Dummy's table, out of the wall camera's view, not the
object's colour; its colour follows the state (yellow blinks) in the visual shape and in a
rendered camera image."""
import colorsys
import math

import numpy as np
import pybullet as pb
import pytest

from lab_sim.lamp import LAMP_DEFAULTS, Lamp
from youbot_lab_description.urdf import rot_rpy
from lab_sim.world import load_config

CFG = load_config()


def test_lamp_on_the_table_outside_hawk_view_and_not_the_object_colour():
    lamp, tb = dict(LAMP_DEFAULTS, **CFG["lamp"]), CFG["table"]
    x, y, z = lamp["xyz"]
    assert abs(x - tb["center"][0]) < tb["size"][0] / 2 - lamp["radius"]
    assert abs(y - tb["center"][1]) < tb["size"][1] / 2 - lamp["radius"]
    assert z == pytest.approx(tb["height"])
    cam = CFG["cameras"]["hawk"]
    rot, pos = rot_rpy(*cam["rpy"]), np.array(cam["xyz"])
    th = math.tan(math.radians(cam["hfov_deg"] / 2))
    tv = th * cam["height"] / cam["width"]
    for dz in (0.0, lamp["height"]):
        for dx, dy in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
            p = rot.T @ (np.array([x + dx * lamp["radius"], y + dy * lamp["radius"], z + dz]) - pos)
            assert p[2] > 0 and (abs(p[0] / p[2]) > th or abs(p[1] / p[2]) > tv)   # outside the image
    lo, hi = CFG["object"]["hsv_min"][0], CFG["object"]["hsv_max"][0]
    for name, rgba in LAMP_DEFAULTS["colors"].items():
        h = colorsys.rgb_to_hsv(*rgba[:3])[0] * 360.0
        assert not lo <= h <= hi, name


@pytest.fixture
def client():
    c = pb.connect(pb.DIRECT)
    yield c
    pb.disconnect(c)


def rgba_of(client, lamp):
    return list(pb.getVisualShapeData(lamp.body, physicsClientId=client)[0][7])


def test_colour_follows_the_state_and_yellow_blinks(client):
    lamp = Lamp(client, {"xyz": [0, 0, 0]})
    c = LAMP_DEFAULTS["colors"]
    lamp.step(0.0)
    assert rgba_of(client, lamp) == pytest.approx(c["off"])
    lamp.set_state("red")
    lamp.step(0.1)
    assert rgba_of(client, lamp) == pytest.approx(c["red"])
    lamp.set_state("yellow")
    seen = set()
    for i in range(20):                         # 1 s of sim time: two blink cycles
        lamp.step(i * 0.05)
        seen.add(tuple(round(v, 3) for v in rgba_of(client, lamp)))
    assert seen == {tuple(round(v, 3) for v in c["yellow"]), tuple(round(v, 3) for v in c["off"])}
    lamp.set_state("bogus")
    lamp.step(2.0)
    assert rgba_of(client, lamp) == pytest.approx(c["off"])


def test_the_lamp_shows_in_a_camera_image(client):
    lamp = Lamp(client, {"xyz": [0, 0, 0]})
    view = pb.computeViewMatrix([0.5, 0, 0.1], [0, 0, 0.1], [0, 0, 1])
    proj = pb.computeProjectionMatrixFOV(30, 1.0, 0.1, 2.0)
    for state in ("green", "red"):
        lamp.set_state(state)
        lamp.step(0.0)
        img = pb.getCameraImage(32, 32, view, proj, renderer=pb.ER_TINY_RENDERER, physicsClientId=client)[2]
        px = np.reshape(np.asarray(img, dtype=np.uint8), (32, 32, 4))[16, 16, :3].astype(int)
        want = np.array(LAMP_DEFAULTS["colors"][state][:3]) * 255
        assert np.argmax(px) == np.argmax(want) and px.max() > 100, (state, px)
