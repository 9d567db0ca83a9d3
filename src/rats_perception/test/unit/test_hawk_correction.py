"""Hawk correction models on synthetic bias fields (no master): the thesis' per-direction factors
leave centimetres on calibration-disjoint placements, ours (thin-plate spline) ≤ 1.5 cm median;
the calibration file format; calibration and test spots stay disjoint."""
import math
import os

import numpy as np
import pytest
import rospkg
import yaml

from lab_sim.sensors import noise
from rats_perception import hawk_correction as hc
from rats_perception import synthetic as sy
from rats_perception.calibration import CALIBRATION_SPOTS, MIN_TEST_DISTANCE, disjoint_placements
from rats_perception.hawk import default_calibration_file

HAWK_T = np.eye(4)
HAWK_T[:3, :3] = sy.looking_down_rotation(math.radians(62.0))
HAWK_T[:3, 3] = [2.0, 0.1, 2.2]
AXES = hc.floor_axes(HAWK_T)
OBJECT_Z = 0.006          # the eraser's centre height: where its points are


def lab_field():
    with open(os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "lab.yaml")) as f:
        return noise.hawk_bias_config(yaml.safe_load(f)["noise"]["hawk_bias"])


# the lab's field and two others of the same physical family (the models must not be tuned to one)
FIELDS = {
    "lab": lab_field(),
    "barrel": noise.hawk_bias_config({"model": "lens", "k1": 0.12, "k2": -0.05, "p1": -0.01, "p2": 0.006,
                                      "shift": [-0.015, 0.02]}),
    "shifted": noise.hawk_bias_config({"model": "lens", "k1": -0.05, "k2": 0.03, "p1": 0.02, "p2": 0.015,
                                       "shift": [0.03, -0.01]}),
}


def measure(xy, field, rng, sigma=0.002):
    """Hawk's uncorrected floor position of an object at xy: the field plus a few mm of noise."""
    p = np.column_stack([xy, np.full(len(xy), OBJECT_Z)])
    return (p + noise.hawk_bias_offset(p, field, HAWK_T))[:, :2] + rng.normal(0.0, sigma, (len(xy), 2))


def calibrate(field, rng):
    spots = np.array(CALIBRATION_SPOTS)
    return hc.Calibration(spots, measure(spots, field, rng), AXES)


@pytest.mark.parametrize("name", sorted(FIELDS))
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_thesis_leaves_centimetres_ours_stays_below_1_5_cm(name, seed):
    rng = np.random.default_rng(seed)
    calib = calibrate(FIELDS[name], rng)
    test = np.array(disjoint_placements(rng, 40))[:, :2]
    meas = measure(test, FIELDS[name], rng)
    raw = np.linalg.norm(meas - test, axis=1)
    thesis = hc.residuals(calib.model("thesis"), meas, test)
    ours = hc.residuals(calib.model("tps"), meas, test)
    assert np.median(raw) > 0.03, "the field is several cm (%.1f)" % (100 * np.median(raw))
    assert np.median(ours) <= 0.015 and np.median(ours) < 0.5 * np.median(thesis), \
        "%s: thesis %.1f cm, ours %.2f cm" % (name, 100 * np.median(thesis), 100 * np.median(ours))
    assert ours.max() < 0.05
    if name == "lab":  # the lab's field reproduces the thesis' table 4 (median 3.4 cm)
        assert 0.02 <= np.median(thesis) <= 0.05, 100 * np.median(thesis)


def test_thesis_model_is_exact_on_per_direction_scales():
    rng = np.random.default_rng(4)
    true = np.column_stack([rng.uniform(0.8, 3.2, 30), rng.uniform(0.7, 2.3, 30)])
    c, ex, ey = (np.array(AXES[k]) for k in ("center", "axis_x", "axis_y"))
    a, b = (true - c) @ ex, (true - c) @ ey
    f = np.array([1.05, 0.93, 1.1, 0.97])   # measured = true offset / factor, per side
    meas = c + (a / np.where(a >= 0, f[0], f[1]))[:, None] * ex + (b / np.where(b >= 0, f[2], f[3]))[:, None] * ey
    model = hc.fit_correction("thesis", meas, true, AXES)
    np.testing.assert_allclose(model.factors, f, rtol=1e-9)
    np.testing.assert_allclose(model.correct(meas), true, atol=1e-9)
    np.testing.assert_allclose(model.correct(meas[0]), true[0], atol=1e-9)
    assert model.correct(meas[0]).shape == (2,)


def test_floor_axes_of_the_wall_camera():
    assert AXES["center"][0] == pytest.approx(2.0)
    assert AXES["center"][1] == pytest.approx(0.1 + 2.2 / math.tan(math.radians(62.0)))
    np.testing.assert_allclose(AXES["axis_x"], [1, 0], atol=1e-12)
    np.testing.assert_allclose(AXES["axis_y"], [0, -1], atol=1e-12)   # image down = towards the camera
    with pytest.raises(ValueError, match="look down"):
        hc.floor_axes(np.eye(4))


def test_calibration_file_roundtrip_and_malformed(tmp_path):
    rng = np.random.default_rng(5)
    calib = calibrate(FIELDS["lab"], rng)
    f = tmp_path / "cal.yaml"
    calib.save(str(f))
    again = hc.Calibration.load(str(f))
    np.testing.assert_allclose(again.measured, calib.measured, atol=1e-6)   # stored to 1 µm
    for kind in hc.MODELS:
        np.testing.assert_allclose(again.model(kind).correct([1.3, 1.4]), calib.model(kind).correct([1.3, 1.4]), atol=1e-5)
    good = yaml.safe_load(f.read_text())
    bad_cases = [
        ({"model": "quadratic_xy"}, "format"),
        (dict(good, version=1), "version"),
        (dict(good, spots=[]), "spots"),
        (dict(good, spots=[{"commanded": [1, 2]}]), "spot 0"),
        (dict(good, spots=[{"commanded": [1, 2], "measured": [1]}]), "measured"),
        (dict(good, spots=[{"commanded": ["a", 2], "measured": [1, 2]}]), "commanded"),
        (dict(good, camera={"center": [1, 2]}), "camera"),
        (dict(good, frame="rose/odom"), "frame"),
        ([1, 2], "format"),
    ]
    for d, match in bad_cases:
        with pytest.raises(ValueError, match=match):
            hc.Calibration.from_dict(d)
    f.write_text("format: [unclosed\n")
    with pytest.raises(ValueError, match="YAML"):
        hc.Calibration.load(str(f))
    with pytest.raises(ValueError, match="unknown Hawk correction"):
        calib.model("spline")
    with pytest.raises(ValueError, match="thesis correction needs"):
        hc.fit_correction("thesis", calib.measured, calib.commanded)
    with pytest.raises(ValueError, match="N = 4"):
        hc.fit_correction("tps", calib.measured[:4], calib.commanded[:3])
    with pytest.raises(ValueError, match="at least 3"):
        hc.fit_correction("tps", calib.measured[:2], calib.commanded[:2])


def test_calibration_and_test_spots_are_disjoint():
    spots = np.array(CALIBRATION_SPOTS)
    for seed in range(5):
        test = np.array(disjoint_placements(np.random.default_rng(seed), 50, keep_away=[(2.6, 1.8)],
                                            exclude_boxes=[(1.6, 1.2, 0.55, 0.4)]))
        d = np.hypot(test[:, None, 0] - spots[None, :, 0], test[:, None, 1] - spots[None, :, 1])
        assert d.min() >= MIN_TEST_DISTANCE
        assert np.hypot(test[:, 0] - 2.6, test[:, 1] - 1.8).min() >= 0.2
        assert not np.any((np.abs(test[:, 0] - 1.6) < 0.55) & (np.abs(test[:, 1] - 1.2) < 0.4))
    # the committed calibration was measured on (a subset of) those marked spots, nowhere else
    calib = hc.Calibration.load(default_calibration_file())
    for x, y in calib.commanded:
        assert min(math.hypot(x - a, y - b) for a, b in CALIBRATION_SPOTS) < 1e-9
    assert len(calib.commanded) >= 15
    with pytest.raises(ValueError, match="test placements"):
        disjoint_placements(np.random.default_rng(0), 5, x_range=(0.9, 0.9), y_range=(0.75, 0.75))
