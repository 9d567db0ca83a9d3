"""Hawk and Eye logic with fake clouds and transforms (no master): FakeContext + fake io."""
import math
import os
import threading
import time

import numpy as np
import pytest

from rats import RatsError
from rats.testing import FakeContext
from rats_msgs.error_codes import ErrorCode

from rats_perception import synthetic as sy
from rats_perception.common import CloudSlot, yaw_mod_pi
from ros_helpers.transforms import transform_matrix
from rats_perception.eye import Eye, FindObjNear, check_view
from rats_perception import hawk_correction as hc
from rats_perception.calibration import CALIBRATION_SPOTS
from rats_perception.hawk import FindObj, Hawk, locate

PINK = (255, 89, 166)
ERASER = [0.060, 0.018, 0.012]
COLOR = {"hsv_min": [310.0, 0.45, 0.55], "hsv_max": [350.0, 1.0, 1.0]}
NOISE = (0.0012, 0.0019, 0.4)
HAWK_XYZ = np.array([2.0, 0.1, 2.2])
HAWK_ROT = sy.looking_down_rotation(math.radians(62.0))



def lab_bias():
    """lab.yaml's Hawk bias field (lab_sim.sensors.noise), as lab_sim applies it."""
    import rospkg
    import yaml
    from lab_sim.sensors import noise
    with open(os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "lab.yaml")) as f:
        return noise.hawk_bias_config(yaml.safe_load(f)["noise"]["hawk_bias"])


BIAS = "lab"


def T_of(xyz, rot):
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = rot, xyz
    return t


def hawk_cloud(x, y, yaw, seed=0, bias=BIAS):
    """The wall camera's view with the object at (x, y, yaw), with lab.yaml's bias field applied
    as lab_sim does (``bias=None``: exact)."""
    c = sy.render(HAWK_XYZ, HAWK_ROT, [sy.Box(x, y, yaw, ERASER, PINK),
                                       sy.Box(x + 0.3, y + 0.2, 0.2, (0.12, 0.06, 0.04), PINK)],
                  noise=NOISE, near=0.8, seed=seed)
    if bias is not None:
        from lab_sim.sensors import noise
        c[..., :3] = noise.apply_hawk_bias(c[..., :3], T_of(HAWK_XYZ, HAWK_ROT), lab_bias())
    return c.reshape(-1, 6)


class FakeHawkIO:
    def __init__(self, clouds, frame="hawk_rgb_optical_frame"):
        self.clouds, self.frame, self.i, self.started, self.stopped = list(clouds), frame, 0, 0, 0

    def start(self):
        self.started += 1

    def stop(self):
        self.stopped += 1

    def now(self):
        return 100.0

    def next_cloud(self, after, timeout):
        if self.i >= len(self.clouds):
            return None, None, None
        self.i += 1
        return self.clouds[self.i - 1], self.frame, 100.0 + self.i

    def lookup(self, target, source, stamp, timeout):
        assert (target, source) == ("map", self.frame)
        return T_of(HAWK_XYZ, HAWK_ROT)


def calibrate_synthetic(spots, seed0=100):
    """calibrate_hawk on rendered clouds: commanded spots and Hawk's uncorrected measurements."""
    meas, cmd = [], []
    for i, (x, y) in enumerate(spots):
        r = locate(hawk_cloud(x, y, 0.7 * i, seed=seed0 + i), T_of(HAWK_XYZ, HAWK_ROT), COLOR, ERASER)
        if r is not None:
            meas.append(r["xyz"][:2])
            cmd.append((x, y))
    return hc.Calibration(cmd, meas, hc.floor_axes(T_of(HAWK_XYZ, HAWK_ROT)))


def test_malformed_calibration_file_leaves_hawk_uncorrected(tmp_path):
    f = tmp_path / "cal.yaml"
    f.write_text("model: quadratic_xy\ndx: 0.5\n")
    assert Hawk(config={"calibration_file": str(f)}).correction.identity
    assert Hawk(config={"calibration_file": str(tmp_path / "missing.yaml")}).correction.identity


def test_find_obj_calibrated_and_writes_memory(tmp_path):
    # calibration on the marked grid; the test placement is not one of its spots
    calib = calibrate_synthetic(CALIBRATION_SPOTS)
    assert len(calib.commanded) >= 20
    f = tmp_path / "cal.yaml"
    calib.save(str(f))
    x, y, yaw = 1.7, 1.35, 0.7
    errs = {}
    for kind in ("tps", "thesis", "none"):
        io = FakeHawkIO([hawk_cloud(x, y, yaw, seed=20 + k) for k in range(3)])
        hawk = Hawk(io=io, config={"calibration_file": str(f), "correction": kind})
        ctx = FakeContext({"object": "objects/eraser"},
                          memory={"objects/eraser/color": COLOR, "objects/eraser/size": ERASER})
        res = FindObj(hawk).execute(ctx)
        pos = ctx.memory.get("objects/eraser/position")
        assert pos["frame"] == "map" and pos["source"] == "hawk" and res["detections"] == 3
        assert res["correction"] == kind and res["calibrated"] == (kind != "none")
        errs[kind] = math.hypot(pos["xyz"][0] - x, pos["xyz"][1] - y)
        assert pos["xyz"][2] == pytest.approx(ERASER[2] / 2)
        assert io.started == io.stopped == 1  # subscribed only while working
        assert len(ctx.feedback_log) == 3 and ctx.feedback_log[-1][0] == 1.0
    assert errs["none"] > 0.03, errs          # the lab's field is several cm here
    assert errs["tps"] < 0.015, errs
    assert errs["tps"] < errs["thesis"], errs


def test_find_obj_with_resolved_ref_writes_back_through_params():
    io = FakeHawkIO([hawk_cloud(2.2, 1.6, 0.1, bias=None)])
    hawk = Hawk(io=io, correction=hc.NoCorrection(), config={"n_clouds": 1})
    ctx = FakeContext({"object": {"$ref": "objects/eraser"}},
                      memory={"objects/eraser": {"color": COLOR, "size": ERASER}})
    res = FindObj(hawk).execute(ctx)
    assert ctx.params["object"]["position"] == res["position"]
    assert math.hypot(res["position"]["xyz"][0] - 2.2, res["position"]["xyz"][1] - 1.6) < 0.01


def test_find_obj_failures_are_clear():
    hawk = Hawk(io=FakeHawkIO([hawk_cloud(9.0, 9.0, 0.0, bias=None)]), correction=hc.NoCorrection(),
                config={"n_clouds": 1})
    ctx = FakeContext({"object": {"color": COLOR, "size": ERASER}})
    with pytest.raises(RatsError) as e:
        FindObj(hawk).execute(ctx)
    assert e.value.code == ErrorCode.PRECONDITION and "not found in 1 wall camera cloud" in str(e.value)
    hawk = Hawk(io=FakeHawkIO([]), correction=hc.NoCorrection())
    with pytest.raises(RatsError) as e:
        FindObj(hawk).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    assert e.value.code == ErrorCode.TIMEOUT
    with pytest.raises(RatsError) as e:
        FindObj(hawk).execute(FakeContext({"object": {"color": {"hsv_min": [0, 0], "hsv_max": [1, 1, 1]},
                                                      "size": ERASER}}))
    assert e.value.code == ErrorCode.SCHEMA
    with pytest.raises(RatsError):  # schema: the framework validates params before execute
        FindObj(hawk).validate({"object": 5})
    FindObj(hawk).validate({"object": "objects/eraser"})


class SilentCameraIO(FakeHawkIO):
    """A camera that never delivers (a dead driver, or a simulator too loaded to render): the
    wait goes through the real one-slot buffer and its timeout."""

    def __init__(self):
        FakeHawkIO.__init__(self, [])
        self.slot = CloudSlot(stamp_of=lambda m: m[2])
        self.waits = []

    def next_cloud(self, after, timeout):
        self.waits.append(timeout)
        with self.slot.hold(after, timeout) as msg:
            return msg if msg is not None else (None, None, None)


def test_find_obj_wait_is_bounded_by_cloud_timeout_and_unsubscribes():
    io = SilentCameraIO()
    hawk = Hawk(io=io, correction=hc.NoCorrection(), config={"cloud_timeout": 0.3})
    t0 = time.monotonic()
    with pytest.raises(RatsError) as e:
        FindObj(hawk).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    took = time.monotonic() - t0
    assert e.value.code == ErrorCode.TIMEOUT
    assert "within 0.3 s of wall time (~cloud_timeout)" in str(e.value)
    assert io.waits == [0.3] and 0.25 < took < 30.0  # one bounded wait, not one per max_clouds
    assert io.started == io.stopped == 1               # the camera is released (it renders no more)


def test_find_obj_judges_what_it_saw_when_the_camera_stops():
    io = FakeHawkIO([hawk_cloud(2.2, 1.6, 0.1, bias=None)])  # one cloud, then nothing
    hawk = Hawk(io=io, correction=hc.NoCorrection(), config={"n_clouds": 3})
    res = FindObj(hawk).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    assert res["detections"] == 1 and res["clouds"] == 1 and io.stopped == 1


# ---- Eye ---------------------------------------------------------------------------------------
# Rose at (1.6, 1.2) facing -x (lab.yaml), arm base 0.15 m up on the plate; camera in candle
# 0.86 m above the floor, tilted 12° from straight down towards the base's +x.
BASE = T_of([1.6, 1.2, 0.0], sy.rot_z(math.pi))
ARM = BASE @ T_of([0.14, 0.0, 0.15], np.eye(3))
CAM_IN_BASE = T_of([0.2, 0.0, 0.86], sy.rot_z(-math.pi / 2) @ sy.looking_down_rotation(math.radians(78.0)))


class FakeEyeIO:
    def __init__(self, cloud, cam_in_base=CAM_IN_BASE):
        self.cloud, self.cam_in_base = cloud, cam_in_base
        self.slot = CloudSlot(stamp_of=lambda m: m[2])
        self.starts = 0

    def start(self):
        self.starts += 1
        if self.cloud is not None:
            self.slot.put((self.cloud, "rose/eye_rgb_optical_frame", 50.0))

    def stop(self):
        pass

    def now(self):
        return 49.0

    def hold(self, after, timeout):
        return self.slot.hold(after, timeout)

    def lookup(self, target, source, stamp, timeout):
        if target == "rose/base_footprint":
            return self.cam_in_base
        assert target == "rose/arm_link_0"
        return np.linalg.inv(ARM) @ BASE @ self.cam_in_base


def eye_cloud(x, y, yaw, seed):
    cam_w = BASE @ CAM_IN_BASE
    boxes = [sy.Box(x, y, yaw, ERASER, PINK), sy.Box(x - 0.1, y + 0.08, 0.3, (0.1, 0.05, 0.03), PINK),
             sy.Box(x + 0.06, y - 0.07, 1.0, ERASER, (25, 64, 230))]
    return sy.render(cam_w[:3, 3], cam_w[:3, :3], boxes, noise=NOISE, seed=seed, rgb_jitter=5).reshape(-1, 6)


def view_centre():
    cam_w = BASE @ CAM_IN_BASE
    z = cam_w[:3, 2]
    t = -cam_w[2, 3] / z[2]
    return cam_w[:3, 3] + t * z


@pytest.mark.parametrize("dx,dy,yaw,seed", [(0.0, 0.0, 0.3, 1), (0.05, -0.04, -1.2, 2), (-0.06, 0.05, 1.5, 3)])
def test_find_obj_near_top_centre_within_3mm_in_arm_frame(dx, dy, yaw, seed):
    c = view_centre()
    x, y = c[0] + dx, c[1] + dy
    io = FakeEyeIO(eye_cloud(x, y, yaw, seed))
    eye = Eye(io=io)
    ctx = FakeContext({"object": "eraser"}, memory={"objects/eraser/color": COLOR, "objects/eraser/size": ERASER})
    res = FindObjNear(eye).execute(ctx)
    pos = res["position"]
    assert pos["frame"] == "rose/arm_link_0"
    truth_local = np.linalg.inv(ARM) @ np.array([x, y, ERASER[2], 1.0])
    err = np.linalg.norm(np.array(pos["xyz"]) - truth_local[:3])
    assert err < 0.003, "eye error %.1f mm" % (err * 1e3)
    yaw_local = yaw - math.pi  # the arm frame is turned by pi (Rose faces -x)
    assert abs(yaw_mod_pi(pos["yaw"] - yaw_local)) < math.radians(2.0)
    assert ctx.memory.get("objects/eraser/local_position") == pos


def test_find_obj_near_precondition_when_not_in_candle():
    tilted = T_of([0.3, 0.0, 0.5], sy.rot_z(-math.pi / 2) @ sy.looking_down_rotation(math.radians(20.0)))
    io = FakeEyeIO(None, cam_in_base=tilted)
    with pytest.raises(RatsError) as e:
        FindObjNear(Eye(io=io)).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    assert e.value.code == ErrorCode.PRECONDITION and "candle" in str(e.value)
    assert io.starts == 0  # nothing subscribed
    assert check_view(CAM_IN_BASE, 0.75, 30.0) is None
    low = CAM_IN_BASE.copy()
    low[2, 3] = 0.62  # lab_sim's fold: looking down, but too low
    assert "above the floor" in check_view(low, 0.75, 30.0)


def test_find_obj_near_not_in_view_and_no_cloud():
    c = view_centre()
    io = FakeEyeIO(eye_cloud(c[0] + 2.0, c[1], 0.0, 4))  # out of view
    with pytest.raises(RatsError) as e:
        FindObjNear(Eye(io=io)).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    assert e.value.code == ErrorCode.PRECONDITION
    eye = Eye(io=FakeEyeIO(None), config={"cloud_timeout": 0.2})
    t0 = time.monotonic()
    with pytest.raises(RatsError) as e:
        FindObjNear(eye).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    assert e.value.code == ErrorCode.TIMEOUT and time.monotonic() - t0 < 2.0


class LateEyeIO(FakeEyeIO):
    """A camera with latency: at the request the slot holds a frame captured before it (stamp
    48, the object elsewhere); frames captured later arrive from a receiver thread after
    ``delay`` s (wall)."""

    def __init__(self, stale, fresh, fresh_stamps, delay=0.2):
        FakeEyeIO.__init__(self, None)
        self.stale, self.fresh, self.fresh_stamps, self.delay = stale, fresh, fresh_stamps, delay

    def start(self):
        self.starts += 1
        self.slot.put((self.stale, "rose/eye_rgb_optical_frame", 48.0))

        def later():
            for st in self.fresh_stamps:
                time.sleep(self.delay)
                self.slot.put((self.fresh, "rose/eye_rgb_optical_frame", st))
        threading.Thread(target=later, daemon=True).start()


def test_find_obj_near_waits_for_a_frame_captured_after_the_request():
    c = view_centre()
    stale = eye_cloud(c[0] + 0.08, c[1] - 0.06, 0.0, 5)       # the scene before the request
    fresh = eye_cloud(c[0], c[1], 0.3, 6)
    io = LateEyeIO(stale, fresh, [48.5, 50.0])                # 48.5: arrives late, still old
    t0 = time.monotonic()
    res = FindObjNear(Eye(io=io)).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    assert time.monotonic() - t0 >= 0.35                      # it waited for the second one
    assert res["position"]["stamp"] == 50.0
    truth_local = np.linalg.inv(ARM) @ np.array([c[0], c[1], ERASER[2], 1.0])
    assert np.linalg.norm(np.array(res["position"]["xyz"]) - truth_local[:3]) < 0.003


def test_find_obj_near_never_uses_an_old_frame():
    c = view_centre()
    old = eye_cloud(c[0], c[1], 0.3, 7)
    eye = Eye(io=LateEyeIO(old, old, [48.9, 49.0], delay=0.05), config={"cloud_timeout": 0.5})
    t0 = time.monotonic()
    with pytest.raises(RatsError) as e:                        # now() = 49: nothing newer comes
        FindObjNear(eye).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}}))
    assert e.value.code == ErrorCode.TIMEOUT and "after 49.000" in str(e.value)
    assert time.monotonic() - t0 < 3.0                         # bounded
    # not_before (the end of the requester's last motion) moves the limit later than the request
    eye = Eye(io=LateEyeIO(old, old, [50.0], delay=0.05), config={"cloud_timeout": 0.5})
    with pytest.raises(RatsError) as e:
        FindObjNear(eye).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}, "not_before": 50.5}))
    assert e.value.code == ErrorCode.TIMEOUT
    eye = Eye(io=LateEyeIO(old, old, [50.0, 51.0], delay=0.05), config={"cloud_timeout": 2.0})
    res = FindObjNear(eye).execute(FakeContext({"object": {"color": COLOR, "size": ERASER}, "not_before": 50.5}))
    assert res["position"]["stamp"] == 51.0
    with pytest.raises(Exception):
        FindObjNear(eye).validate({"object": "eraser", "not_before": "soon"})


def test_cloud_slot_holds_the_cloud_during_analysis():
    slot = CloudSlot(stamp_of=lambda m: m)
    slot.put(1.0)
    with slot.hold(after=0.5, timeout=1.0) as held:
        assert held == 1.0
        slot.put(2.0)       # arrives during the analysis: parked, the held one is unchanged
        slot.put(3.0)       # newer: replaces the parked one (one slot)
        assert held == 1.0
    with slot.hold(after=2.5, timeout=1.0) as held:
        assert held == 3.0
    with slot.hold(after=10.0, timeout=0.1) as held:  # nothing that fresh
        assert held is None
    # a receiver thread delivering while another thread waits
    slot2 = CloudSlot(stamp_of=lambda m: m)
    threading.Timer(0.1, slot2.put, args=(7.0,)).start()
    with slot2.hold(after=5.0, timeout=2.0) as held:
        assert held == 7.0
    assert slot2.received == 1


def test_transform_matrix_and_yaw_helpers():
    t = transform_matrix((1, 2, 3), (0, 0, math.sin(0.25), math.cos(0.25)))
    np.testing.assert_allclose(t[:3, :3], sy.rot_z(0.5), atol=1e-12)
    assert yaw_mod_pi(math.pi - 0.1) == pytest.approx(-0.1)
    with pytest.raises(ValueError):
        transform_matrix((0, 0, 0), (0, 0, 0, 0))
