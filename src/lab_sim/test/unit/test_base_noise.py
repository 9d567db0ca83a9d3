"""Rose's base noise model (SPEC §9) and dead-reckoning odometry."""
import math

import numpy as np
import pytest
import yaml

from lab_sim import base
from lab_sim.world import default_config_path

CFG = yaml.safe_load(open(default_config_path()))["noise"]["base"]
DT = 0.004


def drive(noise, twist, seconds):
    """True and commanded (odometry) poses after driving `twist` for `seconds` from the origin."""
    true, odo = (0.0, 0.0, 0.0), base.Odometry()
    for _ in range(int(round(seconds / DT))):
        true = base.integrate_planar(true, noise.true_twist(twist, DT), DT)
        odo.update(twist, DT)
    dx, dy = noise.stop_slide()
    noise.true_twist((0, 0, 0), DT)
    c, s = math.cos(true[2]), math.sin(true[2])
    true = (true[0] + c * dx - s * dy, true[1] + s * dx + c * dy, true[2])
    return true, odo.pose


def test_noise_off_is_exact():
    n = base.BaseNoise(CFG, np.random.default_rng(1), enabled=False)
    true, odo = drive(n, (0.2, -0.1, 0.05), 3.0)
    assert np.allclose(true, odo, atol=1e-12)


@pytest.mark.parametrize("seed", range(8))
def test_x_falls_3_to_8_percent_short(seed):
    n = base.BaseNoise(CFG, np.random.default_rng(seed))
    true, odo = drive(n, (0.2, 0.0, 0.0), 4.0)     # 0.8 m along base x
    short = 1.0 - true[0] / odo[0]
    assert 0.03 - 0.005 <= short <= 0.08 + 0.002, short
    assert abs(true[1]) < 0.01


def test_y_deviation_larger_and_growing_with_distance_and_speed():
    def excess(d, v, seed=5):
        n = base.BaseNoise(CFG, np.random.default_rng(seed))
        true, odo = drive(n, (0.0, v, 0.0), d / v)
        return true[1] / odo[1] - 1.0
    short, long_, fast = excess(0.3, 0.1), excess(1.5, 0.1), excess(1.5, 0.4)
    assert short < long_ < fast
    assert 0.15 <= excess(1.5, 0.3) <= 0.30        # "y under-reported ~15-30 % on long moves"
    # several times the x error
    nx = base.BaseNoise(CFG, np.random.default_rng(5))
    tx, ox = drive(nx, (0.3, 0.0, 0.0), 5.0)
    assert long_ > 2.0 * (1.0 - tx[0] / ox[0])


@pytest.mark.parametrize("seed", range(6))
def test_y_excess_inside_expected_band(seed):
    d, v = 1.2, 0.25
    lo, hi = base.expected_y_band(CFG, d, v)
    n = base.BaseNoise(CFG, np.random.default_rng(seed))
    true, odo = drive(n, (0.0, v, 0.0), d / v)
    assert lo - 1e-3 <= true[1] / odo[1] - 1.0 <= hi + 1e-3


@pytest.mark.parametrize("seed", range(6))
def test_yaw_drift_at_most_one_degree_per_metre(seed):
    n = base.BaseNoise(CFG, np.random.default_rng(seed))
    true, odo = drive(n, (0.3, 0.0, 0.0), 5.0)     # 1.5 m
    assert odo[2] == 0.0
    dist = math.hypot(true[0], true[1])
    assert abs(math.degrees(true[2])) <= 1.0 * dist + 1e-9


def test_seeded_and_reproducible():
    a = drive(base.BaseNoise(CFG, np.random.default_rng(42)), (0.1, 0.2, 0.0), 3.0)[0]
    b = drive(base.BaseNoise(CFG, np.random.default_rng(42)), (0.1, 0.2, 0.0), 3.0)[0]
    c = drive(base.BaseNoise(CFG, np.random.default_rng(43)), (0.1, 0.2, 0.0), 3.0)[0]
    assert a == b and a != c


def test_new_episode_redraws_factors():
    n = base.BaseNoise(CFG, np.random.default_rng(0))
    a = drive(n, (0.2, 0.0, 0.0), 2.0)[0]
    b = drive(n, (0.2, 0.0, 0.0), 2.0)[0]
    assert a[0] != pytest.approx(b[0], abs=1e-6)


def test_odometry_integrates_rotation_exactly():
    odo = base.Odometry()
    n = 1000
    for _ in range(n):
        odo.update((0.0, 0.0, 0.5), DT)
    assert odo.pose[2] == pytest.approx(base.wrap_angle(n * DT * 0.5), abs=1e-9)
    assert odo.pose[:2] == (0.0, 0.0)
    # drive a circle: back at the start
    odo.reset()
    for _ in range(int(round(2 * math.pi / 0.5 / DT))):
        odo.update((0.25, 0.0, 0.5), DT)
    assert math.hypot(odo.pose[0], odo.pose[1]) < 1e-3


def test_wheel_velocities_mecanum():
    w = base.wheel_velocities((0.1, 0.0, 0.0))
    assert all(v == pytest.approx(0.1 / 0.0475) for v in w)
    w = base.wheel_velocities((0.0, 0.1, 0.0))
    assert w[0] < 0 < w[1] and w[2] > 0 > w[3]
