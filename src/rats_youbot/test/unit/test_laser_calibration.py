"""rats_youbot.laser_calibration on synthetic scans of a still laser: the known per-scan bias and
relative range noise come back, whatever the static errors; edges, mixed pixels and missing returns
stay out; too little data is refused; the file document carries the stated placement accuracy."""
import math

import numpy as np
import pytest
import yaml

from rats_youbot import laser_calibration as LC
from rats_youbot.localization import LOCALIZATION_DEFAULTS


def room_ranges(beams=682):
    """A still laser in a room: two walls and a box (range jumps), some beams without returns."""
    a = np.linspace(-2.09, 2.09, beams)
    rho = np.where(np.abs(a) < 0.9, 1.3 / np.cos(a), 2.6 / np.maximum(np.abs(np.sin(a)), 0.3))
    rho = np.minimum(rho, 3.8)
    rho[300:330] = 0.7                  # a box in front: two range jumps
    rho[600:620] = np.nan               # no return (a dark spot)
    return rho


def synthetic(n, sigma_rel, bias_sigma, seed, static=0.01, mixed=True):
    rng = np.random.default_rng(seed)
    rho = room_ranges()
    rho = rho + static * rng.standard_normal(rho.shape)          # static errors: stay in the mean
    e = sigma_rel * rho * rng.standard_normal((n, rho.size))
    e = np.clip(e, -0.03 * rho, 0.03 * rho)
    r = rho + e + bias_sigma * rng.standard_normal((n, 1))
    if mixed:                                                      # the box's edge beams switch surfaces
        flip = rng.random((n, 2)) < 0.5
        r[:, 299] = np.where(flip[:, 0], rho[299], 0.7 + rng.random(n) * (rho[299] - 0.7))
        r[:, 330] = np.where(flip[:, 1], rho[330], 0.7 + rng.random(n) * (rho[330] - 0.7))
    return r


@pytest.mark.parametrize("sigma_rel,bias_sigma,seed", [(0.01, 0.02, 1), (0.005, 0.0, 2), (0.008, 0.05, 3)])
def test_the_known_noise_comes_back(sigma_rel, bias_sigma, seed):
    got = LC.estimate_laser_noise(synthetic(200, sigma_rel, bias_sigma, seed))
    assert got["range_sigma_rel"] == pytest.approx(sigma_rel, rel=0.05)
    # 200 scans: the standard error of a sigma is ~5 %
    assert got["scan_bias_sigma"] == pytest.approx(bias_sigma, rel=0.2, abs=0.002)
    assert got["scans"] == 200
    assert 500 < got["beams"] < 682 - 20 - 4       # edges, the box's mixed pixels, no-return beams out


def test_a_constant_offset_does_not_enter_the_scan_bias():
    base = LC.estimate_laser_noise(synthetic(100, 0.01, 0.02, 7))
    shifted = LC.estimate_laser_noise(synthetic(100, 0.01, 0.02, 7) + 0.05)
    assert shifted["scan_bias_sigma"] == pytest.approx(base["scan_bias_sigma"], abs=1e-4)
    assert shifted["beams"] == base["beams"]


def test_too_little_data_is_refused():
    with pytest.raises(ValueError, match="at least"):
        LC.estimate_laser_noise(synthetic(LC.MIN_SCANS - 1, 0.01, 0.02, 1))
    with pytest.raises(ValueError, match="steady beams"):
        LC.estimate_laser_noise(np.full((50, 682), np.nan))


def test_the_document_loads_as_localization_params(tmp_path):
    noise = LC.estimate_laser_noise(synthetic(50, 0.01, 0.02, 4))
    doc = LC.calibration_doc(noise, 0.03, 3.0, {"tool": "calibrate_rose", "made": "test"})
    assert set(doc["localization"]) <= set(LOCALIZATION_DEFAULTS)
    assert doc["localization"]["init_sigma_xy"] == 0.03
    path = tmp_path / "rose_calibration.yaml"
    LC.write_calibration(str(path), doc)
    text = path.read_text()
    assert text.startswith("# Rose's localization calibration")
    assert yaml.safe_load(text) == doc
    with pytest.raises(ValueError):
        LC.calibration_doc(noise, 0.0, 3.0, {})
    with pytest.raises(ValueError):
        LC.calibration_doc(noise, 0.03, math.nan, {})
