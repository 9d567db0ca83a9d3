"""Rose's base noise model (SPEC §9, thesis 5.3.3 and table 4) and dead-reckoning odometry."""
import math
import os

import numpy as np
import pytest
import yaml

from lab_sim import base
from lab_sim.world import default_config_path

CFG = yaml.safe_load(open(default_config_path()))["noise"]["base"]
TABLE4 = yaml.safe_load(open(os.path.join(os.path.dirname(default_config_path()), "thesis_table4.yaml")))
DT = 0.004


def drive(noise, twist, seconds):
    """True and commanded (odometry) poses after driving `twist` for `seconds` from the origin."""
    return base.simulate_drive(None, None, [(twist, seconds)], DT, noise=noise)


def test_noise_off_is_exact():
    n = base.BaseNoise(CFG, np.random.default_rng(1), enabled=False)
    true, odo = drive(n, (0.2, -0.1, 0.05), 3.0)
    assert np.allclose(true, odo, atol=1e-12)


def test_config_is_checked():
    with pytest.raises(ValueError, match="unknown keys"):
        base.BaseNoise({"x_shrot": [0.0, 0.1]}, None)
    with pytest.raises(ValueError, match="lo <= hi"):
        base.base_config({"start_delay_s": [0.2, 0.1]})
    with pytest.raises(ValueError, match="accel"):
        base.base_config({"accel": 0.0})


@pytest.mark.parametrize("seed", range(8))
def test_x_steady_speed_3_to_8_percent_short_plus_start_up(seed):
    n = base.BaseNoise(CFG, np.random.default_rng(seed))
    v = []
    for _ in range(int(round(3.0 / DT))):
        v.append(n.true_twist((0.2, 0.0, 0.0), DT)[0])
    steady = v[-1] / 0.2
    assert 1.0 - 0.08 - 1e-9 <= steady <= 1.0 - 0.03 + 1e-9
    n.true_twist((0.0, 0.0, 0.0), DT)
    true, odo = drive(n, (0.2, 0.0, 0.0), 4.0)     # 0.8 m along base x, a new episode
    lo, hi = base.expected_band(CFG, [((0.2, 0.0, 0.0), 4.0)], 0, dt=0.01)
    assert lo - 1e-6 <= true[0] <= hi + 1e-6
    # start-up (delay, wheel spin, acceleration) costs centimetres beyond the 3-8 %
    assert odo[0] - hi > 0.02
    assert abs(true[1]) < 0.01


def test_start_delay_then_acceleration_limit():
    c = base.base_config(CFG)
    n = base.BaseNoise(CFG, None, draws={"x_short": 0.05, "y_scale": 1.0, "yaw_per_m": 0.0,
                                         "start_delay_s": 0.1, "start_slip_s": 0.0})
    v = [n.true_twist((0.3, 0.0, 0.0), DT)[0] for _ in range(int(round(1.0 / DT)))]
    delay_steps = int(round(0.1 / DT))
    assert all(x == 0.0 for x in v[:delay_steps])
    dv = np.diff(v[delay_steps - 1:])
    assert dv.max() <= c["accel"] * DT + 1e-12
    assert v[-1] == pytest.approx(0.3 * 0.95)
    # the stop is abrupt: the next zero command ends the motion at once
    assert n.true_twist((0.0, 0.0, 0.0), DT) == (0.0, 0.0, 0.0)


def test_wheel_spin_at_start():
    draws = {"x_short": 0.05, "y_scale": 1.0, "yaw_per_m": 0.0, "start_delay_s": 0.0, "stop_slip_s": 0.0}
    cfg = dict(CFG, accel=1e3)            # no acceleration limit: the spin alone
    spin = base.simulate_drive(cfg, None, [((0.1, 0.0, 0.0), 2.0)], DT, draws=dict(draws, start_slip_s=0.25))
    grip = base.simulate_drive(cfg, None, [((0.1, 0.0, 0.0), 2.0)], DT, draws=dict(draws, start_slip_s=0.0))
    lost = grip[0][0] - spin[0][0]
    assert lost == pytest.approx(0.1 * 0.95 * 0.25 * (1 - CFG["start_traction"]), rel=0.1)


def test_below_minimum_speed_the_wheels_do_not_turn():
    n = base.BaseNoise(CFG, np.random.default_rng(3))
    true, odo = drive(n, (0.005, -0.009, 0.0), 4.0)
    assert true[:2] == (0.0, 0.0)
    assert odo[0] == pytest.approx(0.02) and odo[1] == pytest.approx(-0.036)


def test_combined_moves_couple():
    draws = {"x_short": 0.05, "y_scale": 1.0, "yaw_per_m": 0.0, "start_delay_s": 0.1,
             "start_slip_s": 0.1, "stop_slip_s": 0.0}
    cfg = dict(CFG, accel=1e3, xy_x_slip=0.0)
    x_only = base.simulate_drive(cfg, None, [((0.1, 0.0, 0.0), 4.0)], DT, draws=draws)[0]
    both = base.simulate_drive(cfg, None, [((0.1, 0.1, 0.0), 4.0)], DT, draws=draws)[0]
    y_only = base.simulate_drive(cfg, None, [((0.0, 0.1, 0.0), 4.0)], DT, draws=draws)[0]
    # x speed gain c * d_y * v_y with d_y = v_y t (commanded): c v_y^2 t^2 / 2 over the move
    assert both[0] - x_only[0] == pytest.approx(CFG["xy_coupling"] * 0.1 ** 2 * 4.0 ** 2 / 2, rel=0.15)
    assert both[1] > y_only[1] + 0.5 * CFG["xy_y_gain"] * 0.35
    # the diagonal slip: the x travel of a combined move falls short by xy_x_slip of itself
    slip = dict(cfg, xy_coupling=0.0, xy_x_slip=0.05)
    both_slip = base.simulate_drive(slip, None, [((0.1, 0.1, 0.0), 4.0)], DT, draws=draws)[0]
    assert both_slip[0] == pytest.approx(0.95 * x_only[0], rel=0.01)
    alone = base.simulate_drive(slip, None, [((0.1, 0.0, 0.0), 4.0)], DT, draws=draws)[0]
    assert alone[0] == pytest.approx(x_only[0], rel=1e-9)        # only while both axes move


def test_y_deviation_larger_and_growing_with_distance_and_speed():
    def excess(d, v, seed=5):          # the steady gain (start-up losses grow with speed too)
        n = base.BaseNoise(dict(CFG, accel=1e3), None, draws={
            "x_short": 0.05, "y_scale": 1.0, "yaw_per_m": 0.0, "start_delay_s": 0.0,
            "start_slip_s": 0.0, "stop_slip_s": 0.0})
        true, odo = drive(n, (0.0, v, 0.0), d / v)
        return true[1] / odo[1] - 1.0
    short, long_, fast = excess(0.3, 0.1), excess(1.2, 0.1), excess(1.2, 0.3)
    assert 0.0 < short < long_ < fast
    # several times the x error
    nx = base.BaseNoise(CFG, np.random.default_rng(5))
    tx, ox = drive(nx, (0.3, 0.0, 0.0), 4.0)
    assert long_ > 2.0 * (1.0 - tx[0] / ox[0])


Y_BAND = {}


@pytest.mark.parametrize("seed", range(6))
def test_y_excess_inside_expected_band(seed):
    d, v = 1.2, 0.25
    if not Y_BAND:
        Y_BAND["band"] = base.expected_y_band(CFG, d, v)
    lo, hi = Y_BAND["band"]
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


def test_thesis_schedule():
    legs = base.thesis_schedule(0.3, -0.8)
    assert legs[0][0] == (0.1, -base.thesis_speed(0.8), 0.0)
    odo = base.simulate_drive(CFG, None, legs, DT, enabled=False)[1]
    assert odo[0] == pytest.approx(0.3, abs=1e-3) and odo[1] == pytest.approx(-0.8, abs=1e-3)
    assert base.thesis_speed(0.001) >= 0.01
    assert base.thesis_schedule(0.0, 0.0) == []


def class_moves(cls, rng, short=(0.2, 0.45), long_=(0.6, 1.0)):
    d = {}
    for part in cls.split("+"):
        lo, hi = short if part.endswith("short") else long_
        d[part[0]] = float(rng.uniform(lo, hi)) * rng.choice([-1.0, 1.0])
    return d.get("X", 0.0), d.get("Y", 0.0)


@pytest.mark.parametrize("cls", TABLE4["classes"])
def test_eta_like_the_thesis_table4(cls):
    """Driven the thesis' way over 30 seeded moves per class, the median odometry error is near
    the thesis' median η of that class (η_y only where y moves; the thesis' combined classes
    disagree among themselves on η_x, so those get x2)."""
    runs = np.array([r["eta"] for r in TABLE4["runs"] if r["class"] == cls])
    got = []
    for seed in range(30):
        rng = np.random.default_rng(100 + seed)
        dx, dy = class_moves(cls, rng)
        true, odo = base.simulate_drive(CFG, rng, base.thesis_schedule(dx, dy), 0.01)
        got.append(base.eta(true, odo, dx, dy))
    got = 100.0 * np.array(got)
    rx = np.median(got[:, 0]) / np.median(runs[:, 0])
    lim = 1.5 if "+" not in cls else 2.0
    assert 1.0 / lim <= rx <= lim, (cls, rx)
    if "Y" in cls:
        ry = np.median(got[:, 1]) / np.median(runs[:, 1])
        assert 1.0 / 1.5 <= ry <= 1.5, (cls, ry)
        assert np.mean(got[:, 1] < 0) > 0.8        # odometry behind on y, as in every thesis run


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
