"""make_sensors + maybe_publish without a master: rates in sim time, the subscriber gate,
message contents, the error boundary (fake World and fake publishers)."""
import math

import numpy as np
import pytest

from lab_sim.sensors import camera
from lab_sim.sensors.ros_io import make_sensors
from lab_sim.sensors import testing as st
from ros_helpers import clouds

PINK = (1.0, 0.35, 0.65, 1.0)


class FakePub(object):
    def __init__(self, topic, msg_type):
        self.topic, self.msg_type = topic, msg_type
        self.connections = 0
        self.msgs = []

    def get_num_connections(self):
        return self.connections

    def publish(self, msg):
        self.msgs.append(msg)


class FakeWorld(object):
    """The World contract the sensors use: client, config, body(), link_pose(), camera_pose()."""

    def __init__(self):
        self.client, _ = st.connect()
        st.build_room(self.client)
        self.object = st.add_box(self.client, [1.0, 1.3, 0.006], [0.03, 0.009, 0.006], PINK)
        self.rose = st.add_box(self.client, [1.6, 1.2, 0.075], [0.29, 0.19, 0.075])
        hawk_T = st.look_at([2.0, 0.1, 2.2], [2.0, 1.273, 0.0])
        self.config = {
            "cameras": {
                "hawk": {"xyz": hawk_T[:3, 3].tolist(), "width": 640, "height": 480,
                         "hfov_deg": 58.0, "near": 0.8, "far": 3.5, "rate_hz": 5.0},
                "eye": {"frame": "rose/eye_rgb_optical_frame", "width": 640, "height": 480,
                        "hfov_deg": 58.0, "near": 0.8, "far": 3.5, "rate_hz": 5.0},
            },
            "laser": {"frame": "rose/laser_link", "steps": 682, "angle_increment_deg": 0.3515625,
                      "range_min": 0.02, "range_max": 4.0, "rate_hz": 10.0},
        }
        self.hawk_T = hawk_T
        self.eye_T = st.look_at([1.2, 1.2, 0.9], [1.0, 1.25, 0.0])
        self.laser_T = st.pose([1.6 - 0.3, 1.2, 0.2], math.pi)
        self.fail = False

    def body(self, name):
        return {"rose": self.rose}[name]

    def camera_pose(self, name):
        return self.hawk_T

    def link_pose(self, body, link):
        if self.fail:
            raise RuntimeError("link_pose exploded")
        return {"eye_rgb_optical_frame": self.eye_T, "laser_link": self.laser_T}[link]


@pytest.fixture(scope="module")
def world():
    w = FakeWorld()
    yield w
    st.disconnect(w.client)


@pytest.fixture
def sensors(world):
    pubs = {}

    def factory(topic, msg_type):
        pubs[topic] = FakePub(topic, msg_type)
        return pubs[topic]
    sens = make_sensors(world, {"enabled": False}, np.random.default_rng(0), publisher_factory=factory)
    return {s.name: s for s in sens}, pubs


def run(sensors, t_end, dt=0.004):
    for k in range(int(round(t_end / dt))):
        for s in sensors.values():
            s.maybe_publish(k * dt)


def test_topics_frames_and_types(sensors):
    sens, pubs = sensors
    assert set(sens) == {"hawk", "eye", "laser"}
    assert {s.topic: s.frame_id for s in sens.values()} == {
        "/hawk/depth_registered/points": "hawk_rgb_optical_frame",
        "/rose/eye/depth_registered/points": "rose/eye_rgb_optical_frame",
        "/rose/scan": "rose/laser_link"}
    assert pubs["/rose/scan"].msg_type.__name__ == "LaserScan"
    assert pubs["/hawk/depth_registered/points"].msg_type.__name__ == "PointCloud2"


def test_nothing_is_rendered_without_subscribers(sensors, monkeypatch):
    sens, pubs = sensors
    calls = []
    import pybullet
    real_image, real_rays = pybullet.getCameraImage, pybullet.rayTestBatch
    monkeypatch.setattr(pybullet, "getCameraImage",
                        lambda *a, **k: calls.append("image") or real_image(*a, **k))
    monkeypatch.setattr(pybullet, "rayTestBatch",
                        lambda *a, **k: calls.append("rays") or real_rays(*a, **k))
    run(sens, 1.0)
    assert calls == []
    assert all(not p.msgs for p in pubs.values())
    assert sens["hawk"].skipped == 5 and sens["laser"].skipped == 10
    pubs["/rose/scan"].connections = 1                     # the probe itself works
    sens["laser"].maybe_publish(5.0)
    assert calls == ["rays"]


def test_rates_in_sim_time_and_stamps(sensors):
    sens, pubs = sensors
    for p in pubs.values():
        p.connections = 1
    run(sens, 1.0)
    hawk = pubs["/hawk/depth_registered/points"].msgs
    scans = pubs["/rose/scan"].msgs
    assert len(hawk) == 5 and len(pubs["/rose/eye/depth_registered/points"].msgs) == 5
    assert len(scans) == 10
    stamps = [m.header.stamp.to_sec() for m in hawk]
    assert np.allclose(np.diff(stamps), 0.2, atol=0.005)
    assert np.allclose(np.diff([m.header.stamp.to_sec() for m in scans]), 0.1, atol=0.005)
    m = hawk[0]
    assert (m.height, m.width, m.is_dense, m.header.frame_id) == (480, 640, False,
                                                                 "hawk_rgb_optical_frame")


def test_hawk_cloud_shows_the_object_in_its_colour(sensors, world):
    sens, pubs = sensors
    pubs["/hawk/depth_registered/points"].connections = 1
    sens["hawk"].maybe_publish(100.0)
    xyz, rgb = clouds.from_cloud_msg(pubs["/hawk/depth_registered/points"].msgs[-1])
    T = world.hawk_T
    pm = xyz.reshape(-1, 3).astype(np.float64) @ T[:3, :3].T + T[:3, 3]
    hsv = st.rgb_to_hsv(rgb).reshape(-1, 3)
    obj = (hsv[:, 0] > 310) & (hsv[:, 0] < 350) & (hsv[:, 1] > 0.45) & (hsv[:, 2] > 0.3)
    assert obj.sum() > 20
    assert np.allclose(np.nanmean(pm[obj], axis=0)[:2], [1.0, 1.3], atol=0.01)


def test_eye_and_scan_contents(sensors, world):
    sens, pubs = sensors
    for p in pubs.values():
        p.connections = 1
    sens["eye"].maybe_publish(50.0)
    sens["laser"].maybe_publish(50.0)
    xyz, _ = clouds.from_cloud_msg(pubs["/rose/eye/depth_registered/points"].msgs[-1])
    assert np.isfinite(xyz[..., 2]).mean() > 0.9          # the floor ~0.9 m below
    scan = pubs["/rose/scan"].msgs[-1]
    r = np.array(scan.ranges)
    a = scan.angle_min + scan.angle_increment * np.arange(len(r))
    ahead = r[np.argmin(np.abs(a))]
    assert ahead == pytest.approx(1.3, abs=1e-3)           # east wall straight ahead, through Rose
    assert len(r) == 682


def test_error_boundary_keeps_running(sensors, world):
    sens, pubs = sensors
    pubs["/rose/scan"].connections = 1
    world.fail = True
    try:
        assert sens["laser"].maybe_publish(200.0) is False
        assert sens["laser"].errors == 1
    finally:
        world.fail = False
    assert sens["laser"].maybe_publish(200.2) is True


def test_sim_time_going_back_restarts_the_schedule(sensors):
    sens, pubs = sensors
    pubs["/rose/scan"].connections = 1
    las = sens["laser"]
    assert las.maybe_publish(10.0) and not las.maybe_publish(10.05)
    assert las.maybe_publish(0.0)                          # /lab_sim/reset: time restarts
    assert not las.maybe_publish(0.05) and las.maybe_publish(0.1)


def test_bad_sensor_config_leaves_the_others_running(world):
    import copy
    bad = copy.deepcopy(world.config)
    bad["cameras"]["eye"]["near"] = -1.0                 # invalid: near must be > 0
    good_cfg, world.config = world.config, bad
    try:
        sens = make_sensors(world, None, None, publisher_factory=FakePub)
    finally:
        world.config = good_cfg
    assert sorted(s.name for s in sens) == ["hawk", "laser"]
    with pytest.raises(ValueError, match="unknown keys"):
        make_sensors(world, {"depth": {"sigma": 1.0}}, None, publisher_factory=FakePub)


def test_noise_goes_where_the_lab_file_says(world):
    lab_noise = {"depth": {}, "laser": {}, "hawk_bias": {"origin": [2.0, 1.5], "dx": [0.02]}}
    sens = {s.name: s for s in make_sensors(world, lab_noise, np.random.default_rng(1),
                                            publisher_factory=FakePub)}
    assert sens["hawk"].bias["enabled"] and sens["hawk"].depth_noise["enabled"]
    assert not sens["eye"].bias["enabled"] and sens["eye"].depth_noise["enabled"]
    assert sens["laser"].laser_noise["enabled"]
    off = {s.name: s for s in make_sensors(world, dict(lab_noise, enabled=False),
                                           np.random.default_rng(1), publisher_factory=FakePub)}
    assert not any([off["hawk"].bias["enabled"], off["hawk"].depth_noise["enabled"],
                    off["laser"].laser_noise["enabled"]])
    # the Hawk's published points, noise on vs off: shifted by the bias (2 cm in map x), and noisy
    xyz_on, _ = sens["hawk"].frame()
    xyz_off, _ = off["hawk"].frame()
    T = world.hawk_T
    both = np.isfinite(xyz_on[..., 2]) & np.isfinite(xyz_off[..., 2])
    d_map = (xyz_on[both] - xyz_off[both]).astype(np.float64) @ T[:3, :3].T
    assert np.median(d_map[:, 0]) == pytest.approx(0.02, abs=1e-3)
    assert np.std(d_map[:, 2]) > 1e-3


def test_latency_and_frame_interval(world):
    """A camera with latency_s 0.5 and rate_hz 2 (the Eye's defaults): a frame every 0.5 s of
    sim time, each published 0.5 s after its capture and stamped with the capture time."""
    import copy
    cfg = copy.deepcopy(world.config)
    cfg["cameras"]["eye"].update(rate_hz=2.0, latency_s=0.5)
    sent = []
    now = [0.0]

    class ClockPub(FakePub):
        def publish(self, msg):
            sent.append((now[0], msg.header.stamp.to_sec()))

    class W(object):
        client, body, link_pose, camera_pose = world.client, world.body, world.link_pose, world.camera_pose
        config = cfg

    def factory(topic, msg_type):
        pub = (ClockPub if topic == "/rose/eye/depth_registered/points" else FakePub)(topic, msg_type)
        pub.connections = 1 if topic == "/rose/eye/depth_registered/points" else 0
        return pub
    sens = {s.name: s for s in make_sensors(W(), {"enabled": False}, np.random.default_rng(0),
                                            publisher_factory=factory)}
    eye = sens["eye"]
    dt = 0.004
    for k in range(int(round(3.0 / dt))):
        now[0] = k * dt
        eye.maybe_publish(now[0])
    stamps = [s for _, s in sent]
    assert np.allclose(np.diff(stamps), 0.5, atol=0.005)
    assert np.allclose([t - s for t, s in sent], 0.5, atol=dt + 1e-9)
    assert len(sent) == 5                                  # captured at 0 .. 2.0, sent 0.5 .. 2.5
    with pytest.raises(ValueError, match="latency_s"):
        camera.camera_config({"latency_s": -1.0})
