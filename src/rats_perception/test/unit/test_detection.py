"""detect_objects / match_object / pointcloud2_to_array on ray-cast synthetic clouds (no master)."""
import inspect
import math
import re

import numpy as np
import pytest

import rats_perception as rp
from rats_perception import _core
from rats_perception import synthetic as sy

PINK = (255, 89, 166)            # the eraser's colour (h ≈ 332°)
BLUE = (25, 64, 230)
PINK_MIN, PINK_MAX = [310.0, 0.45, 0.55], [350.0, 1.0, 1.0]
ERASER = (0.060, 0.018, 0.012)
NOISE = (0.0012, 0.0019, 0.4)    # SPEC §9 depth noise model

# Eye-like view: 0.86 m above the floor, tilted 12° from straight down (SPEC §2, lab.yaml).
CAM = np.array([1.0, 0.5, 0.86])
ROT = sy.looking_down_rotation(math.radians(78.0))


def yaw_err(a, b):
    return abs((a - b + math.pi / 2) % math.pi - math.pi / 2)


def scene(obj_xy, obj_yaw, seed, extra=()):
    boxes = [sy.Box(obj_xy[0], obj_xy[1], obj_yaw, ERASER, PINK),
             # another colour, same size, beside it
             sy.Box(obj_xy[0] + 0.10, obj_xy[1] + 0.02, 0.7, ERASER, BLUE),
             # the same colour, other sizes: a larger block and a small cube
             sy.Box(obj_xy[0] - 0.12, obj_xy[1] + 0.08, -0.3, (0.10, 0.05, 0.03), PINK),
             sy.Box(obj_xy[0] + 0.02, obj_xy[1] - 0.09, 0.2, (0.02, 0.02, 0.012), PINK)] + list(extra)
    return sy.render(CAM, ROT, boxes, noise=NOISE, seed=seed, rgb_jitter=6)


@pytest.mark.parametrize("seed,xy,yaw", [
    (1, (1.00, 0.69), 0.3),
    (2, (0.95, 0.72), -1.1),
    (3, (1.05, 0.64), 1.45),
    (4, (0.98, 0.75), 0.0),
])
def test_right_box_centre_and_yaw(seed, xy, yaw):
    cloud = scene(xy, yaw, seed).reshape(-1, 6)
    dets = rp.detect_objects(cloud, PINK_MIN, PINK_MAX)
    assert len(dets) == 3, "three pink boxes expected, got %d" % len(dets)   # blue one filtered out
    best = rp.match_object(dets, ERASER, tolerance=0.3)
    assert best is not None
    centre_w = CAM + ROT @ best["center"]
    truth = np.array([xy[0], xy[1], ERASER[2] / 2])
    err = np.linalg.norm(centre_w - truth)
    assert err < 0.003, "centre off by %.1f mm" % (err * 1e3)
    assert yaw_err(rp.yaw_of(best["rotation"], ROT), yaw) < math.radians(2.0)
    assert best["extent"][0] == pytest.approx(ERASER[0], abs=0.006)
    assert best["extent"][1] == pytest.approx(ERASER[1], abs=0.006)
    # the top surface lies at the box's height
    top_w = CAM + ROT @ best["top_center"]
    assert top_w[2] == pytest.approx(ERASER[2], abs=0.003)


def test_hue_range_wraps_through_zero():
    red = (250, 20, 35)  # h ≈ 356°
    cloud = sy.render(CAM, ROT, [sy.Box(1.0, 0.69, 0.5, ERASER, red)], noise=NOISE, seed=5)
    dets = rp.detect_objects(cloud.reshape(-1, 6), [340.0, 0.5, 0.4], [20.0, 1.0, 1.0])
    assert len(dets) == 1
    assert rp.detect_objects(cloud.reshape(-1, 6), [20.0, 0.5, 0.4], [340.0, 1.0, 1.0]) == []


def test_hawk_geometry_with_noise_within_a_centimetre():
    cam = np.array([2.0, 0.1, 2.2])
    rot = sy.looking_down_rotation(math.radians(62.0))
    boxes = [sy.Box(1.0, 1.3, 0.3, ERASER, PINK), sy.Box(2.6, 1.8, 0.5, (0.05, 0.05, 0.05), BLUE),
             sy.Box(1.8, 2.0, 0.0, (0.12, 0.06, 0.04), PINK)]
    cloud = sy.render(cam, rot, boxes, noise=NOISE, near=0.8, seed=7)
    # at 2.5 m points lie ~5 mm apart with ~1 cm noise: Hawk clusters with 2 cm (1 cm splits
    # the large block into fragments)
    dets = rp.detect_objects(cloud.reshape(-1, 6), PINK_MIN, PINK_MAX, cluster_tolerance=0.02)
    assert len(dets) == 2
    # at 2.5 m the depth noise (σ ≈ 1 cm) widens the 18 mm box: an absolute slack absorbs it
    best = rp.match_object(dets, ERASER, 0.3, abs_tolerance=0.012)
    assert best is not None and best["num_points"] < dets[0]["num_points"]  # not the big block
    c = cam + rot @ best["center"]
    assert np.hypot(c[0] - 1.0, c[1] - 1.3) < 0.01


def test_large_same_colour_distractor_is_one_box_and_the_object_still_matches():
    """Issue 11 item 7's scene: a 0.6 x 0.35 m box of the object's colour near the wall camera
    (> 10 000 points) is one cluster with the right footprint (its axes from a subsample), and
    the eraser is still found where it lies."""
    cam = np.array([2.0, 0.1, 2.2])
    rot = sy.looking_down_rotation(math.radians(62.0))
    boxes = [sy.Box(1.0, 1.3, 0.3, ERASER, PINK), sy.Box(2.5, 0.95, 0.3, (0.6, 0.35, 0.08), PINK)]
    cloud = sy.render(cam, rot, boxes, noise=NOISE, near=0.8, seed=8)
    dets, info = rp.detect_objects(cloud.reshape(-1, 6), PINK_MIN, PINK_MAX, cluster_tolerance=0.02,
                                   min_points=10, return_info=True)
    assert info["num_colour"] > 10000
    assert len(dets) == 2 and dets[0]["num_points"] > 10000
    big = dets[0]
    assert big["extent"][0] == pytest.approx(0.6, abs=0.03) and big["extent"][1] == pytest.approx(0.35, abs=0.03)
    c = cam + rot @ big["center"]
    assert np.hypot(c[0] - 2.5, c[1] - 0.95) < 0.02
    assert abs(rp.yaw_mod_pi(rp.yaw_of(big["rotation"], rot) - 0.3)) < math.radians(2.0)
    best = rp.match_object(dets, ERASER, 0.3, abs_tolerance=0.012)
    assert best is dets[1]
    c = cam + rot @ best["center"]
    assert np.hypot(c[0] - 1.0, c[1] - 1.3) < 0.01
    # as Hawk calls it: the distractor is rejected before its box is computed, the eraser's
    # detection is the same to the last bit
    limit = rp.match_footprint_limit(ERASER, 0.3, 0.012)
    early, info = rp.detect_objects(cloud.reshape(-1, 6), PINK_MIN, PINK_MAX, cluster_tolerance=0.02,
                                    min_points=10, max_footprint=limit, return_info=True)
    assert info["num_rejected"] == 1 and len(early) == 1
    for key in ("center", "rotation", "extent", "top_center", "obb_center", "obb_rotation", "obb_extent"):
        assert np.array_equal(early[0][key], best[key]), key
    assert rp.match_object(early, ERASER, 0.3, abs_tolerance=0.012) is early[0]


def test_all_nan_and_object_free_clouds_give_nothing():
    nan = np.full((480 * 640, 6), np.nan, dtype=np.float32)
    assert rp.detect_objects(nan, PINK_MIN, PINK_MAX) == []
    floor_only = sy.render(CAM, ROT, [sy.Box(1.0, 0.7, 0.0, ERASER, BLUE)], noise=NOISE).reshape(-1, 6)
    dets, info = rp.detect_objects(floor_only, PINK_MIN, PINK_MAX, return_info=True)
    assert dets == [] and info["num_valid"] > 0


def test_packed_pointcloud2_view_is_zero_copy_and_matches():
    cloud = scene((1.0, 0.69), 0.3, 9)
    msg = sy.make_pointcloud2(cloud, "rose/eye_rgb_optical_frame")
    arr = rp.pointcloud2_to_array(msg)
    assert arr.shape == (480, 640)
    assert np.shares_memory(arr, np.frombuffer(msg.data, dtype=np.uint8))
    np.testing.assert_array_equal(arr["x"], cloud[..., 0])
    a = rp.detect_objects(arr, PINK_MIN, PINK_MAX)
    b = rp.detect_objects(cloud.reshape(-1, 6), PINK_MIN, PINK_MAX)
    assert len(a) == len(b) == 3
    np.testing.assert_allclose(a[0]["center"], b[0]["center"], atol=1e-6)


def test_pointcloud2_view_equals_read_points():
    import sensor_msgs.point_cloud2 as pc2
    cloud = scene((1.0, 0.69), 0.3, 11)[100:110, 200:230]
    cloud[0, :5, :3] = np.nan
    msg = sy.make_pointcloud2(cloud)
    arr = rp.pointcloud2_to_array(msg).reshape(-1)
    ref = list(pc2.read_points(msg, field_names=("x", "y", "z", "rgb"), skip_nans=False))
    assert len(ref) == arr.size
    for (x, y, z, rgb), a in zip(ref, arr):
        np.testing.assert_array_equal([x, y, z], [a["x"], a["y"], a["z"]])
        assert np.float32(rgb).view(np.uint32) == a["rgb"].view(np.uint32)


def test_pointcloud2_with_row_padding():
    cloud = scene((1.0, 0.69), 0.3, 10)[:200, :300]
    msg = sy.make_pointcloud2(cloud)
    pad = 24
    rows = [msg.data[i * msg.row_step:(i + 1) * msg.row_step] + b"\0" * pad for i in range(msg.height)]
    msg.data, msg.row_step = b"".join(rows), msg.row_step + pad
    arr = rp.pointcloud2_to_array(msg)
    np.testing.assert_array_equal(arr["z"], cloud[..., 2])
    msg.data = msg.data[:-100]
    with pytest.raises(ValueError, match="bytes"):
        rp.pointcloud2_to_array(msg)


@pytest.mark.parametrize("cloud,match", [
    (np.zeros((10, 6), dtype=np.float64), "float32"),
    (np.zeros((10, 5), dtype=np.float32), r"\(N, 6\)"),
    (np.zeros((0, 6), dtype=np.float32), "empty"),
    ([[0, 0, 0, 0, 0, 0]], "numpy"),
    (np.zeros(4, dtype=[("x", "f4"), ("y", "f4")]), "lacks"),
])
def test_bad_cloud_raises_value_error(cloud, match):
    with pytest.raises(ValueError, match=match):
        rp.detect_objects(cloud, PINK_MIN, PINK_MAX)


@pytest.mark.parametrize("kw,match", [
    (dict(hsv_min=[400, 0, 0]), "hue"),
    (dict(hsv_max=[350, 2, 1]), "saturation"),
    (dict(hsv_min=[1, 2]), "three"),
    (dict(plane_threshold=0), "plane_threshold"),
    (dict(cluster_tolerance=-1.0), "cluster_tolerance"),
    (dict(min_points=0), "min_points"),
    (dict(max_footprint=0.0), "max_footprint"),
    (dict(max_footprint=float("nan")), "max_footprint"),
])
def test_bad_parameters_raise_value_error(kw, match):
    args = dict(hsv_min=PINK_MIN, hsv_max=PINK_MAX)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        rp.detect_objects(np.zeros((10, 6), dtype=np.float32), **args)


def test_match_object_prefers_size_and_rejects_misfits():
    def det(l, w, n=100):
        return {"extent": np.array([l, w, 0.01]), "num_points": n}
    dets = [det(0.10, 0.05), det(0.061, 0.019), det(0.02, 0.02)]
    assert rp.match_object(dets, ERASER) is dets[1]
    assert rp.match_object([det(0.10, 0.05)], ERASER) is None
    assert rp.match_object([det(0.06, 0.06)], ERASER) is None            # square: wrong aspect
    assert rp.match_object([det(0.062, 0.028)], ERASER) is None          # too wide without slack
    assert rp.match_object([det(0.062, 0.028)], ERASER, abs_tolerance=0.01) is not None
    assert rp.match_object([], ERASER) is None
    with pytest.raises(ValueError):
        rp.match_object(dets, [0.06, -1, 0.01])


def test_match_footprint_limit_bounds_every_match():
    """No detection that match_object accepts has a floor diagonal above the limit."""
    rng = np.random.default_rng(3)
    for tol, abs_tol in ((0.3, 0.0), (0.3, 0.012), (0.1, 0.005)):
        limit = rp.match_footprint_limit(ERASER, tol, abs_tol)
        assert limit == pytest.approx(math.hypot(0.06 * (1 + tol) + abs_tol, 0.018 * (1 + tol) + abs_tol))
        accepted = 0
        for l, w in rng.uniform(0.0, 0.12, size=(3000, 2)):
            d = {"extent": np.array([l, w, 0.01]), "num_points": 50}
            if rp.match_object([d], ERASER, tol, abs_tol) is not None:
                accepted += 1
                assert math.hypot(l, w) <= limit
        assert accepted > 10
    with pytest.raises(ValueError):
        rp.match_footprint_limit([0.06, 0.0, 0.01])


def test_rgb_to_hsv_and_pack():
    h, s, v = rp.rgb_to_hsv(*PINK)
    assert 330 < h < 335 and s == pytest.approx(1 - 89 / 255, abs=1e-3) and v == pytest.approx(1.0)
    packed = rp.pack_rgb(1, 2, 3)
    assert packed.view(np.uint32) == 0x010203


def test_degenerate_clouds_do_not_raise_or_spam(capfd):
    rng = np.random.default_rng(0)
    same = np.zeros((200, 6), np.float32)
    same[:, 2], same[:, 3:] = 1.0, PINK
    assert len(rp.detect_objects(same, PINK_MIN, PINK_MAX)) <= 1   # no floor: PCL's raw box
    wild = rng.normal(size=(5000, 6)).astype(np.float32)
    wild[:, 3:] = rng.uniform(0, 255, (5000, 3))
    wild[::10, 0], wild[::7, 1] = np.inf, 1e30
    for d in rp.detect_objects(wild, [0, 0, 0], [360, 1, 1], min_points=1):
        assert np.isfinite(d["center"]).all()
    assert rp.fit_lines_2d(np.zeros((50, 2))) == []
    assert "isSampleGood" not in capfd.readouterr().err


def _binding_defaults(fn):
    """{parameter: default} from a pybind11 function's signature line (``name: type = value``)."""
    return {k: float(v) for k, v in re.findall(r"(\w+): [^,=()]+ = ([-+.\w]+)", fn.__doc__.splitlines()[0])}


@pytest.mark.parametrize("api,core,defaults", [
    (rp.detect_objects, _core.detect_objects, _core.detect_defaults),
    (rp.fit_lines_2d, _core.fit_lines_2d, _core.line_fit_defaults),
])
def test_defaults_are_written_once_in_the_cpp_headers(api, core, defaults):
    """detection.h / line_fit.h hold the defaults: the binding's arguments and the Python API take
    theirs from a default-constructed params struct (max_footprint: None in Python is 0 = off)."""
    cpp = defaults()
    assert cpp and _binding_defaults(core) == {k: float(v) for k, v in cpp.items()}
    sig = inspect.signature(api).parameters
    shared = [k for k in cpp if k in sig and k != "max_footprint"]
    assert len(shared) >= 4
    assert {k: sig[k].default for k in shared} == {k: cpp[k] for k in shared}
    cpp[shared[0]] = -1                      # a fresh dict per call: editing it changes nothing
    assert defaults()[shared[0]] != -1
