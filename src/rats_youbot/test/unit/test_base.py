"""Rose's base without ROS: the map, the localization on synthetic scans and odometry, move
planning, the driver on a fake slipping base, the rose member's base actions, base_guard."""
import math
import os

import numpy as np
import pytest
import yaml

from rats import RatsError
from rats.testing import FakeContext
from rats_msgs.error_codes import ErrorCode
from rats_youbot import base as B
from rats_youbot import base_testing
from rats_youbot import localization as L
from rats_youbot.base_guard import BaseGuard
from rats_youbot.base_map import LabMap
from rats_youbot.base_testing import FakeBase
from rats_youbot.testing import FakeClock

HERE = os.path.dirname(os.path.abspath(__file__))
MAP_FILE = os.path.join(HERE, "..", "..", "config", "lab_map.yaml")
LAB_YAML = os.path.join(HERE, "..", "..", "..", "lab_sim", "config", "lab.yaml")


@pytest.fixture(scope="module")
def lab_map():
    return LabMap.load(MAP_FILE)


def setup_base(lab_map, kind="fused", start=None, initial=None, thesis=False, **kw):
    clock = FakeClock()
    base = FakeBase(clock, lab_map, start=start, **kw)
    loc = L.make_localizer(kind, lab_map, initial_pose=initial if initial is not None else start)
    base.attach(loc)
    driver = B.BaseDriver(base.io(), loc, lab_map, closed_loop=(kind == "fused"), thesis=thesis)
    return clock, base, loc, driver


def truth_error(base, target):
    return math.hypot(base.true[0] - target[0], base.true[1] - target[1])


# ---- the map -------------------------------------------------------------------------------
def test_map_matches_the_lab_description(lab_map):
    """The RATS-side map is a copy: keep it honest against lab_sim's lab file."""
    with open(LAB_YAML) as f:
        lab = yaml.safe_load(f)
    assert list(lab_map.size) == list(lab["room"]["size"])
    assert [(a, b, d) for a, b, d in lab_map.recesses] == [(r["x"][0], r["x"][1], r["depth"]) for r in lab["room"]["recesses"]]
    table = dict((name, rect) for name, rect in lab_map.obstacles)["table"]
    c, s = lab["table"]["center"], lab["table"]["size"]
    assert np.allclose(table.min(axis=0), [c[0] - s[0] / 2, c[1] - s[1] / 2])
    assert np.allclose(table.max(axis=0), [c[0] + s[0] / 2, c[1] + s[1] / 2])
    r = lab["robots"]["rose"]["base"]
    assert np.allclose(lab_map.start, [r["xyz"][0], r["xyz"][1], r["yaw"]])


def test_map_pieces_and_footprint_checks(lab_map):
    names = [p.name for p in lab_map.pieces]
    assert names.count("east") == 1 and sum(n.startswith("recess") for n in names) == 2
    rec = [p for p in lab_map.pieces if p.name.startswith("recess")][0]
    assert rec.offset == pytest.approx(0.15) and list(rec.normal) == [0.0, -1.0]
    yaw = math.pi
    assert lab_map.check_pose(1.6, 2.4, yaw) is None
    assert "outside the room" in lab_map.check_pose(0.1, 2.0, yaw)           # plate half-length 0.30
    assert "outside the room" in lab_map.check_pose(2.0, 0.15, yaw)          # half-width 0.198
    assert "table" in lab_map.check_pose(2.0, 3.1, yaw)
    assert "not finite" in lab_map.check_pose(float("nan"), 1.0, yaw)
    assert "blocked" in lab_map.check_path((1.0, 3.2), (3.0, 3.2), yaw, margin=0.03)


# ---- the wall lines ------------------------------------------------------------------------
def synthetic_scan(base_pose, lab_map, sigma=0.01, seed=1):
    from rats_perception.synthetic import scan_2d
    from rats_youbot.base_testing import map_segments
    pts = scan_2d(map_segments(lab_map), L.compose(base_pose, (0.28, 0.0, 0.0)), sigma_rel=sigma, seed=seed)
    return pts[np.all(np.isfinite(pts), axis=1)]


@pytest.mark.parametrize("err", [(0.0, 0.0, 0.0), (0.0, 0.05, 0.0), (0.0, -0.05, 0.0), (0.04, 0.05, 0.01)])
def test_walls_next_to_the_recess_are_assigned_by_position_along_the_wall(lab_map, err):
    """In front of a window recess (x 1..2) the laser sees the recess back 15 cm behind the face;
    with an estimate off by 5 cm across the wall each piece still gets its own points."""
    true = (1.6, 0.45, math.pi - 0.005)
    pts = synthetic_scan(true, lab_map)
    lp_true = L.compose(true, (0.28, 0.0, 0.0))
    guess = tuple(np.add(lp_true, err))
    obs = {o.piece: o for o in L.extract_walls(pts, guess, lab_map)}
    pieces = {p.name: p for p in lab_map.pieces}
    assert {"east", "recess_0"} <= set(obs)
    for name, o in obs.items():
        d_true, a_true = L.predict_wall(pieces[name], lp_true)
        assert abs(o.distance - d_true) < max(0.01, 3 * o.sigma_d), name
        if o.angle is not None:
            assert abs(L.wrap(o.angle - a_true)) < math.radians(1.5), name


def test_fused_recovers_from_odometry_wrong_by_5_cm_next_to_the_recess(lab_map):
    """The thesis' run 9: odometry 5 cm off across the window wall. The fused estimate converges
    on the truth (the wall face, not the recess 15 cm behind it)."""
    true = (1.5, 0.5, math.pi)
    for dy in (0.05, -0.05):
        clock, base, loc, _ = setup_base(lab_map, start=true, initial=(true[0], true[1] + dy, true[2]))
        loc.P = np.diag([0.05 ** 2, 0.05 ** 2, math.radians(1.0) ** 2])
        clock.sleep(1.5)                      # 15 scans, standing still
        p = loc.pose()
        assert loc.updates >= 10
        assert math.hypot(p[0] - true[0], p[1] - true[1]) < 0.01, (dy, p)


@pytest.mark.parametrize("err", [(0.04, -0.03, 4.0), (-0.05, 0.05, -5.0), (0.0, -0.06, 6.0)])
def test_fused_finds_a_hand_placed_start_before_the_first_drive(lab_map, err):
    """Rose put down by hand (lab_sim: 2 cm / 2 deg, 1 sigma; here 2-3 sigma off) with the shipped
    calibration's priors and a per-scan bias: standing still, the estimate reaches the true pose
    from the nominal one within 2 s of scans."""
    with open(os.path.join(HERE, "..", "..", "config", "rose_calibration.yaml")) as f:
        cal = yaml.safe_load(f)["localization"]
    nominal = lab_map.start
    true = (nominal[0] + err[0], nominal[1] + err[1], L.wrap(nominal[2] + math.radians(err[2])))
    clock = FakeClock()
    base = FakeBase(clock, lab_map, start=true, scan_bias=cal["scan_bias_sigma"], seed=3)
    loc = L.make_localizer("fused", lab_map, initial_pose=nominal, config=cal)
    base.attach(loc)
    clock.sleep(2.0)                          # 20 scans, standing still
    p = loc.pose()
    assert math.hypot(p[0] - true[0], p[1] - true[1]) < 0.01, (err, p)
    assert abs(L.wrap(p[2] - true[2])) < math.radians(0.5), (err, p)


def _thesis_after_move(lab_map, true, believed):
    """The thesis localizer at the true pose, believing (odometry) ``believed`` after a move."""
    clock, base, loc, _ = setup_base(lab_map, kind="thesis", start=true)
    base.odom_offset = (0.0, 0.0, 0.0)
    loc.fact = believed
    clock.sleep(0.3)
    loc.after_move(believed[:2])
    return loc


@pytest.mark.parametrize("dy", [0.06, -0.12, -0.25])
def test_thesis_method_uses_the_laser_value_whatever_odometry_says(lab_map, dy):
    """Thesis 6.5: odometry only chooses between the candidate lines; the laser's value l is then
    used, however far from odometry o (table 4: |η| up to 31 cm, o along y short of l). The
    window row seen beside the wall face lies 15 cm farther: odometry nearer the face chooses the
    face, y comes from the laser and η = o - l is the odometry error."""
    true = (2.6, 0.9, math.pi)
    loc = _thesis_after_move(lab_map, true, (true[0] + 0.04, true[1] + dy, true[2]))
    p = loc.pose()
    assert abs(p[0] - true[0]) < 0.02 and abs(p[1] - true[1]) < 0.02, p
    c = loc.last_correction
    assert c["odometry"][1] - c["laser"][1] == pytest.approx(dy, abs=0.02)


def test_thesis_method_lets_odometry_choose_the_window_row_as_in_run_9(lab_map):
    """Thesis 6.5 / 7.3 run 9: in front of a window recess the laser sees the wall face and the
    recess back 15 cm behind it; odometry picks the nearer one - the wrong one when it is off by
    more than half the recess depth."""
    true = (1.5, 0.5, math.pi)
    good = _thesis_after_move(lab_map, true, (true[0], true[1] + 0.03, true[2]))
    assert abs(good.pose()[1] - true[1]) < 0.02
    assert len(good.last_correction["candidates"][1]) >= 2        # the face and the window row
    fooled = _thesis_after_move(lab_map, true, (true[0], true[1] + 0.10, true[2]))
    assert abs(fooled.pose()[1] - (true[1] + 0.15)) < 0.02        # the window row taken for the wall


def test_odometry_reset_restarts_at_the_initial_pose(lab_map):
    clock, base, loc, _ = setup_base(lab_map)
    loc.on_odom(clock.now(), (0.5, 0.3, 0.0))
    loc.on_odom(clock.now() + 0.02, (0.0, 0.0, 0.0))
    assert loc.resets == 1
    p = loc.pose()
    assert np.allclose(p[:2], lab_map.start[:2]) and abs(L.wrap(p[2] - lab_map.start[2])) < 1e-9


def test_scan_points_skip_invalid_ranges():
    pts = L.scan_points([1.0, float("inf"), float("nan"), 0.01, 2.0], -0.1, 0.05, 0.02, 4.0)
    assert pts.shape == (2, 2)
    assert np.allclose(np.linalg.norm(pts, axis=1), [1.0, 2.0])


# ---- planning --------------------------------------------------------------------------------
def test_axis_speed_and_base_frame():
    cfg = dict(B.BASE_DEFAULTS)
    assert B.axis_speed(0.001, cfg) == cfg["v_min"] == 0.01     # never below the platform's minimum
    assert B.axis_speed(5.0, cfg) == cfg["v_max"]
    assert B.axis_speed(0.1, cfg) == pytest.approx(cfg["gain"] * 0.1)
    bx, by = B.base_frame(-1.0, 0.5, math.pi)      # facing the east wall: map -x = base +x
    assert bx == pytest.approx(1.0) and by == pytest.approx(-0.5)
    assert B.planned_time(1.2, 0.0, cfg) > 1.2 / cfg["v_max"]


# ---- driving ---------------------------------------------------------------------------------
@pytest.mark.parametrize("target", [(1.6, 2.4), (1.5, 0.45), (0.6, 1.2), (3.2, 0.9), (2.9, 2.6)])
def test_fused_move_base_within_2_cm_of_the_truth_while_odometry_is_off(lab_map, target):
    clock, base, loc, driver = setup_base(lab_map, slip_y=0.3, short_x=0.07)
    res = driver.move(target)
    err = truth_error(base, target)
    odo = math.hypot(*res.odom_error)
    print("target %s: truth error %.4f m, |odometry - estimate| %.4f m, %d moves" % (target, err, odo, res.moves))
    assert res.reached and 1 <= res.moves <= 5
    assert err < 0.02
    est_err = math.hypot(res.x - base.true[0], res.y - base.true[1])
    assert est_err < 0.02
    assert base.commands[-1] == (0.0, 0.0, 0.0)
    assert all(c[2] == 0.0 for c in base.commands)                     # never rotates
    moving = [c for c in base.commands if c[:2] != (0.0, 0.0)]
    assert all(max(abs(c[0]), abs(c[1])) >= 0.01 - 1e-12 for c in moving)   # never below 0.01 m/s


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_fused_move_base_with_a_per_scan_range_bias(lab_map, seed):
    """Every scan 2 cm (1 σ) long or short as a whole (lab_sim's scan_bias_sigma): the filter
    treats it as common to the scan and averages it over scans."""
    for target in ((3.2, 0.9), (0.6, 2.2)):
        clock, base, loc, driver = setup_base(lab_map, slip_y=0.3, short_x=0.07, scan_bias=0.02, seed=seed)
        res = driver.move(target)
        assert truth_error(base, target) < 0.02, (seed, target)
        assert math.hypot(res.x - base.true[0], res.y - base.true[1]) < 0.015


def test_long_y_move_odometry_is_off_by_more_than_the_estimate(lab_map):
    clock, base, loc, driver = setup_base(lab_map, slip_y=0.3)
    res = driver.move((1.6, 2.4))
    assert abs(res.odom_error[1]) > 0.1          # odometry under-reports y by ~30 %
    assert truth_error(base, (1.6, 2.4)) < 0.02


def test_thesis_open_loop_drive(lab_map):
    """Thesis 6.5: one open-loop drive at the thesis' speeds (<= 0.12 m/s), then the laser update;
    the reached pose is the result however far it is from the target (no tolerance, no 2nd move)."""
    clock, base, loc, driver = setup_base(lab_map, kind="thesis", thesis=True, slip_y=0.3)
    log = _timed_commands(base)
    res = driver.move((1.6, 2.4), gentle=True)          # holding changes nothing in the thesis
    assert res.moves == 1 and not res.reached
    assert truth_error(base, (1.6, 2.4)) > 0.1          # the thesis' weakness on long y moves
    assert (res.x, res.y) == pytest.approx(base.true[:2], abs=0.03)     # ... which the laser sees
    assert res.odom_error[1] == pytest.approx(2.4 - base.true[1], abs=0.03)    # η = o - l
    assert abs(res.odom_error[1]) > 0.1
    assert max(max(abs(vx), abs(vy)) for _, vx, vy in log) == pytest.approx(0.12)


@pytest.mark.parametrize("d,v", [(0.004, 0.05), (0.1, 0.05), (0.3, 0.1), (0.5, 0.1), (1.2, 0.12)])
def test_thesis_speed_by_distance_and_time_is_distance_over_speed(d, v):
    """6.5: per axis a speed by case distinction on the distance, t = r / v."""
    cfg = dict(B.BASE_DEFAULTS)
    assert B.thesis_axis_speed(d, cfg) == pytest.approx(v)
    speed, cut, end = B.thesis_profile(-d, cfg)
    assert speed == pytest.approx(-v) and cut == end == pytest.approx(d / v)
    assert B.thesis_profile(0.0, cfg) == (0.0, 0.0, 0.0)


def _timed_commands(base):
    """base.send also records (motion time, vx, vy)."""
    log, send = [], base.send

    def timed(vx, vy, wz):
        log.append((base.clock.now(), vx, vy))
        send(vx, vy, wz)
    base.send = timed
    return log


def _assert_ramped(log, v_max, accel):
    """Every command within v_max per axis, every change of it within accel x the time since the last."""
    assert log and all(max(abs(vx), abs(vy)) <= v_max + 1e-9 for _, vx, vy in log)
    for (t0, x0, y0), (t1, x1, y1) in zip(log, log[1:]):
        assert max(abs(x1 - x0), abs(y1 - y0)) <= accel * (t1 - t0) + 1e-9, (t0, t1, x0, x1, y0, y1)


def test_holding_drives_slower_and_ramps_its_velocity(lab_map):
    """While the gripper holds something move_base keeps holding_v_max (m/s per axis) and changes
    its velocity at most holding_accel (m/s^2) per axis, and still ends within 2 cm (fused)."""
    cfg = B.BASE_DEFAULTS
    clock, base, loc, driver = setup_base(lab_map, slip_y=0.3, short_x=0.07)
    log = _timed_commands(base)
    res = driver.move((1.6, 2.4), gentle=True)
    assert res.reached and truth_error(base, (1.6, 2.4)) < 0.02
    _assert_ramped(log, cfg["holding_v_max"], cfg["holding_accel"])
    assert max(abs(vy) for _, _, vy in log) == pytest.approx(cfg["holding_v_max"])
    clock, base, loc, driver = setup_base(lab_map, slip_y=0.3, short_x=0.07)
    log = _timed_commands(base)
    driver.move((1.6, 2.4))
    assert max(abs(vy) for _, _, vy in log) == pytest.approx(cfg["v_max"])     # not holding: as before


@pytest.mark.parametrize("target", [(1.6, 2.4), (1.3, 1.15), (1.48, 1.2)])
def test_holding_open_loop_still_covers_the_planned_distance(lab_map, target):
    """The thesis' open loop drives each axis for a time; with the holding ramps that time grows
    by v / a (and the speed drops to sqrt(d a) on short moves) so an exact base still arrives."""
    clock, base, loc, driver = setup_base(lab_map, kind="thesis", slip_y=0.0, short_x=0.0, yaw_per_m=0.0)
    log = _timed_commands(base)
    driver.move(target, max_moves=1, gentle=True)
    _assert_ramped(log, B.BASE_DEFAULTS["holding_v_max"], B.BASE_DEFAULTS["holding_accel"])
    assert truth_error(base, target) < 0.006


@pytest.mark.parametrize("target,reason", [((float("nan"), 1.0), "SCHEMA"), ((1.6, float("inf")), "SCHEMA"),
                                           ((6.0, 1.0), "UNREACHABLE"), ((0.1, 1.2), "UNREACHABLE"),
                                           ((2.0, 3.3), "UNREACHABLE"), ((1.6, 3.2), "UNREACHABLE")])
def test_bad_targets_fail_and_nothing_moves(lab_map, target, reason):
    clock, base, loc, driver = setup_base(lab_map)
    with pytest.raises(B.BaseError) as e:
        driver.move(target)
    assert e.value.reason == reason
    assert base.commands == []


def test_cancel_stops_at_once(lab_map):
    clock, base, loc, driver = setup_base(lab_map)
    calls = [0]

    def cancel():
        calls[0] += 1
        return calls[0] > 20

    with pytest.raises(B.BaseError) as e:
        driver.move((1.6, 2.4), cancel=cancel)
    assert e.value.reason == "CANCELED"
    assert base.commands[-1] == (0.0, 0.0, 0.0)
    assert any(c != (0.0, 0.0, 0.0) for c in base.commands)


def test_silent_odometry_and_a_blocked_base_are_hardware_failures(lab_map):
    clock, base, loc, driver = setup_base(lab_map)
    base.silent = True
    clock.sleep(2.0)
    with pytest.raises(B.BaseError) as e:
        driver.move((1.6, 2.0))
    assert e.value.reason == "HARDWARE" and "odometry" in e.value.message
    clock, base, loc, driver = setup_base(lab_map)
    base.blocked = True
    with pytest.raises(B.BaseError) as e:
        driver.move((1.6, 2.0))
    assert e.value.reason == "HARDWARE" and base.commands[-1] == (0.0, 0.0, 0.0)


def test_a_stalled_simulator_is_not_a_dead_driver(lab_map):
    """A simulator starved by a loaded machine for 1.5 s wall in mid-drive: its clock and its
    odometry stop together; the odometry is late in wall time only, so the drive goes on. When the
    clock runs on and the odometry stops, that is a dead driver (HARDWARE)."""
    clock, base, loc, driver = setup_base(lab_map)
    stall = {}

    def starve(dt):
        if clock.t > 100.5 and "until" not in stall:
            stall["until"] = clock.w + 1.5
            clock.rate = 0.0
        elif clock.rate == 0.0 and clock.w >= stall["until"]:
            clock.rate = 1.0
    clock.hooks.insert(0, starve)
    res = driver.move((1.6, 1.6))
    assert "until" in stall and res.reached, res
    clock, base, loc, driver = setup_base(lab_map)
    clock.hooks.append(lambda dt: setattr(base, "silent", clock.t > 100.5))
    with pytest.raises(B.BaseError) as e:
        driver.move((1.6, 2.4))
    assert e.value.reason == "HARDWARE" and "odometry" in e.value.message


# ---- the rose member -------------------------------------------------------------------------
def make_rose(lab_map):
    # about the base: it moves without the signal light (test_light.py tests the announcement)
    return base_testing.make_rose(lab_map)


def test_rose_member_move_base_and_loc(lab_map):
    m, base = make_rose(lab_map)
    announced = []
    m.before_motion = lambda ctx, what: announced.append(what)
    ctx = FakeContext({"x": 1.6, "y": 2.0}, member=m)
    res = m.actions["move_base"].execute(ctx)
    assert set(res) >= {"x", "y", "yaw", "moves", "odom_error"} and len(res["odom_error"]) == 2
    assert announced == ["base"] * res["moves"]
    assert ctx.feedback_log and ctx.feedback_log[-1][0] == 1.0
    assert truth_error(base, (1.6, 2.0)) < 0.02
    ctx = FakeContext({}, member=m)
    loc = m.actions["loc"].execute(ctx)
    assert loc["frame"] == "map" and loc["source"] == "fused"
    assert np.asarray(loc["covariance"]).shape == (3, 3)
    assert math.hypot(loc["x"] - base.true[0], loc["y"] - base.true[1]) < 0.02
    assert ctx.memory.get("robots/rose/pose")["x"] == loc["x"]
    assert {"move_base", "loc", "candle", "gripper_close"} <= set(m.actions)


def test_rose_member_bad_targets_are_error_codes(lab_map):
    m, base = make_rose(lab_map)
    announced = []
    m.before_motion = lambda ctx, what: announced.append(what)
    for params, code in (({"x": float("nan"), "y": 1.0}, ErrorCode.SCHEMA), ({"x": 2.0, "y": 3.4}, ErrorCode.UNREACHABLE),
                         ({"x": -1.0, "y": 1.0}, ErrorCode.UNREACHABLE)):
        with pytest.raises(RatsError) as e:
            m.actions["move_base"].execute(FakeContext(params, member=m))
        assert e.value.code == code, params
    assert base.commands == [] and announced == []
    from rats.protocol import encode
    from rats_msgs.envelope import make_envelope
    env = m.handle_goal(encode(make_envelope("rose", "move_base", {"x": 1.0})))
    assert env["header"]["error_code"] == ErrorCode.MISSING_PARAM
    env = m.handle_goal(encode(make_envelope("rose", "move_base", {"x": 1.0, "y": 2.0, "speed": 1})))
    assert env["header"]["error_code"] == ErrorCode.SCHEMA
    assert m.actions["move_base"].cost(FakeContext({"x": 1.6, "y": 2.0}, member=m)) > 0
    assert base.commands == []


def test_rose_member_cancel_is_aborted_by_core(lab_map):
    m, base = make_rose(lab_map)
    ctx = FakeContext({"x": 1.6, "y": 2.4}, member=m)
    n = [0]
    ctx.cancel_requested = lambda: (n.__setitem__(0, n[0] + 1) or n[0] > 10)
    with pytest.raises(RatsError) as e:
        m.actions["move_base"].execute(ctx)
    assert e.value.code == ErrorCode.ABORTED_BY_CORE
    assert base.commands[-1] == (0.0, 0.0, 0.0)


# ---- base_guard ------------------------------------------------------------------------------
def test_base_guard_stops_only_a_moving_base_of_a_silent_member():
    t = [0.0]
    sent, logs = [], []
    g = BaseGuard(lambda: sent.append(1), lambda: t[0], logs.append, member="rose", timeout=1.0)
    g.on_odom((0.2, 0.0, 0.0))
    t[0] = 5.0
    assert not g.tick()                      # never heard of rose: not armed
    g.on_heartbeat("dummy")
    assert not g.tick()
    g.on_heartbeat("rose")
    t[0] = 5.9
    assert not g.tick() and sent == []       # heartbeat 0.9 s ago
    t[0] = 6.05
    assert g.tick() and sent == [1] and len(logs) == 1
    assert g.tick() and len(sent) == 2 and len(logs) == 1   # keeps stopping, logs once
    g.on_odom((0.0, 0.0, 0.0))
    assert not g.tick() and len(sent) == 2                  # still: nothing to do
    g.on_heartbeat("rose")
    g.on_odom((0.0, 0.1, 0.0))
    t[0] = 6.5
    assert not g.tick()
