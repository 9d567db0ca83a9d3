"""The signal light's state machine on a test-driven clock, its member, and the arm members'
announcement hook (ArmMember.before_motion); no ROS, no master."""
import threading
import time

import pytest

import rats_ik
from rats import RatsError
from rats.testing import FakeContext, run_action
from rats_msgs.error_codes import ErrorCode
from rats_youbot.light import GREEN, RED, YELLOW, MotionDetector, SignalLight, SignalLightMember
from rats_youbot.member import ArmMember
from rats_youbot.testing import FakeArm, FakeClock

WAIT = 5.0   # s wall: bound of every wait in these tests


class DrivenClock:
    """Motion time set by the test (``t``), real wall time; sleep() yields briefly. Lets a
    warn() block in one thread while the test advances time and feeds readings."""

    def __init__(self, t=10.0):
        self.t = float(t)

    def now(self):
        return self.t

    def wall(self):
        return time.monotonic()

    def sleep(self, seconds):
        time.sleep(min(seconds, 0.002))


class Log:
    def __init__(self):
        self.lines = []

    def info(self, msg):
        self.lines.append(("info", msg))

    def warn(self, msg):
        self.lines.append(("warn", msg))


def make(t=10.0, **cfg):
    clock = DrivenClock(t)
    published = []
    light = SignalLight(clock, published.append, cfg, Log())
    return light, clock, published


def settle_green(light, clock, still=2.0):
    clock.t += still + 0.01
    assert light.tick() == GREEN


def in_thread(fn, *args):
    box = {}

    def run():
        try:
            box["result"] = fn(*args)
        except Exception as e:  # noqa: BLE001 - handed to the test
            box["error"] = e
    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th, box


def wait_for(pred, timeout=WAIT):
    end = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > end:
            return False
        time.sleep(0.001)
    return True


def test_motion_detector_thresholds():
    d = MotionDetector(0.01)
    assert d.update(0.0, [0.0, 0.0]) is False          # first reading: a reference only
    assert d.update(0.02, [0.0001, 0.0]) is False      # 0.005 rad/s
    assert d.update(0.04, [0.0004, 0.0]) is True       # 0.015 rad/s
    assert d.update(0.04, [1.0, 0.0]) is False         # same stamp judges nothing
    assert d.update(0.03, [1.0, 0.0]) is False         # older stamp: a new reference
    assert d.update(0.05, [1.0, 0.0]) is False


def test_starts_red_until_still_then_green():
    light, clock, pub = make()
    assert pub == [RED]
    for i in range(50):                                 # 1 s of still readings
        clock.t += 0.02
        light.sample("rose#arm", clock.t, [1.0] * 5)
        assert light.tick() == RED
    clock.t += 1.0
    assert light.tick() == GREEN and pub == [RED, GREEN]


def test_a_warn_right_after_the_start_blinks_too():
    light, clock, pub = make()
    assert light.tick() == RED                          # start-up: unknown, nothing seen moving
    t0 = clock.t
    th, box = in_thread(light.warn, "rose", "arm")
    assert wait_for(lambda: light.state == YELLOW)
    clock.t = t0 + 5.0
    th.join(WAIT)
    assert box["result"]["blinked"] is True and light.episodes == 1 and pub == [RED, YELLOW, RED]


def test_a_warn_after_start_up_motion_blinks_and_a_later_one_in_red_does_not():
    light, clock, pub = make()
    light.motion("rose#arm")                            # the arm settles after the start
    clock.t += 0.5
    t0 = clock.t
    th, box = in_thread(light.warn, "rose", "arm")
    assert wait_for(lambda: light.state == YELLOW)      # nobody was warned yet: blink
    clock.t = t0 + 5.0
    th.join(WAIT)
    assert box["result"]["blinked"] is True
    light.motion("rose#arm")
    assert light.warn("dummy", "arm")["blinked"] is False


def test_warn_from_green_blinks_five_seconds_then_red_then_green_two_seconds_after():
    light, clock, pub = make()
    settle_green(light, clock)
    t0 = clock.t
    th, box = in_thread(light.warn, "rose", "arm")
    # the state is computed at once, the warn thread publishes it a moment later: wait for the publication
    assert wait_for(lambda: light.state == YELLOW and pub[-1] == YELLOW), pub
    for _ in range(49):                                 # 4.9 s: still blinking, warn still blocks
        clock.t += 0.1
        light.tick()
    assert th.is_alive() and light.state == YELLOW
    clock.t = t0 + 5.0
    th.join(WAIT)
    assert not th.is_alive() and box["result"]["blinked"] is True and box["result"]["waited"] >= 5.0
    assert light.tick() == RED and light.episodes == 1
    # the announced motion runs for 3 s; red all along, green 2 s after it stopped
    q = [1.0] * 5
    for i in range(150):
        clock.t += 0.02
        q = [v + 0.01 for v in q]
        light.sample("rose#arm", clock.t, q)
        assert light.tick() == RED
    stopped = clock.t
    while light.tick() == RED:
        clock.t += 0.02
        light.sample("rose#arm", clock.t, q)
        assert clock.t - stopped < 2.1
    assert clock.t - stopped >= 2.0 - 1e-9
    assert pub == [RED, GREEN, YELLOW, RED, GREEN] and light.unannounced == 0


def test_second_warn_joins_the_running_blink():
    light, clock, pub = make()
    settle_green(light, clock)
    t0 = clock.t
    a, box_a = in_thread(light.warn, "rose", "arm")
    assert wait_for(lambda: light.state == YELLOW)
    clock.t = t0 + 2.0
    b, box_b = in_thread(light.warn, "dummy", "gripper")
    time.sleep(0.05)
    assert a.is_alive() and b.is_alive()
    clock.t = t0 + 5.0
    a.join(WAIT)
    b.join(WAIT)
    assert box_a["result"]["blinked"] is True and box_b["result"]["blinked"] is False
    assert box_b["result"]["waited"] == pytest.approx(3.0)
    assert light.episodes == 1 and pub.count(YELLOW) == 1


def test_warn_inside_red_returns_at_once_and_holds_red():
    light, clock, pub = make()
    settle_green(light, clock)
    light.motion("rose/odom")                          # an unannounced motion: red at once
    assert light.tick() == RED and light.unannounced == 1
    assert any(kind == "warn" for kind, _ in light._log.lines)
    clock.t += 1.9
    r = light.warn("rose", "base")
    assert r == {"state": RED, "waited": 0.0, "blinked": False}
    clock.t += 1.9                                      # 3.8 s after the motion, 1.9 s after the warn
    assert light.tick() == RED
    clock.t += 0.2
    assert light.tick() == GREEN and light.episodes == 0


def test_motion_during_the_blink_shows_red_and_is_counted():
    light, clock, pub = make()
    settle_green(light, clock)
    t0 = clock.t
    th, box = in_thread(light.warn, "rose", "arm")
    assert wait_for(lambda: light.state == YELLOW)
    clock.t = t0 + 1.0
    light.motion("dummy#arm")
    assert light.tick() == RED and light.unannounced == 1
    clock.t = t0 + 5.0
    th.join(WAIT)
    assert box["result"]["waited"] >= 5.0               # the announcer still waits the whole blink


def test_never_green_while_something_moves():
    light, clock, pub = make()
    settle_green(light, clock)
    x = 0.0
    light.sample("rose/odom", clock.t, [x, 0.0, 0.0], "base")   # the reference reading
    for i in range(500):                                # 10 s of slow base motion (0.01 m/s)
        clock.t += 0.02
        x += 0.0002
        light.sample("rose/odom", clock.t, [x, 0.0, 0.0], "base")
        assert light.tick() == RED


def test_cancel_timeout_and_dead_clock():
    light, clock, pub = make(clock_stall=0.2, wall_timeout=0.5)
    settle_green(light, clock)
    canceled = threading.Event()
    canceled.set()
    with pytest.raises(RatsError) as e:
        light.warn("rose", "arm", canceled.is_set)
    assert e.value.code == ErrorCode.ABORTED_BY_CORE
    with pytest.raises(RatsError) as e:                 # the clock does not advance: simulator dead
        light.warn("rose", "arm")
    assert e.value.code == ErrorCode.HARDWARE

    light, clock, pub = make(clock_stall=5.0, wall_timeout=0.3)
    settle_green(light, clock)
    stop = threading.Event()

    def crawl():                                        # sim time crawls: 0.1 s per wall second
        while not stop.is_set():
            clock.t += 0.0001
            time.sleep(0.001)
    th = threading.Thread(target=crawl, daemon=True)
    th.start()
    try:
        with pytest.raises(RatsError) as e:
            light.warn("rose", "arm")
        assert e.value.code == ErrorCode.TIMEOUT
    finally:
        stop.set()
        th.join(WAIT)


def test_bad_config_is_refused():
    with pytest.raises(ValueError):
        SignalLight(DrivenClock(), config={"blink_time": -1})
    with pytest.raises(ValueError):
        SignalLight(DrivenClock(), config={"blnk_time": 5})


def test_a_clock_reset_restarts_the_quiet_time():
    light, clock, pub = make(t=100.0)
    settle_green(light, clock)
    light.motion("rose#arm")
    clock.t = 1.0                                       # the simulator restarted its clock
    assert light.tick() == RED
    clock.t = 3.1
    assert light.tick() == GREEN


# ---- the member ------------------------------------------------------------------------------
class FakeLightIO:
    def __init__(self, clock):
        self.clock = clock
        self.published = []
        self.started = None

    def publish(self, state):
        self.published.append(state)

    def start(self, light):
        self.started = light


def test_member_warn_and_state_actions_and_schema():
    clock = DrivenClock()
    io = FakeLightIO(clock)
    m = SignalLightMember(io=io)
    assert io.started is m.light and sorted(m.actions) == ["safe", "state", "warn"]
    clock.t += 2.1
    assert run_action(m.actions["state"])[0]["state"] == GREEN
    assert m.actions["warn"].cost(FakeContext({})) == pytest.approx(5.0)
    t0 = clock.t
    th, box = in_thread(run_action, m.actions["warn"], {"robot": "rose", "what": "base"})
    assert wait_for(lambda: m.light.state == YELLOW)
    assert m.actions["warn"].cost(FakeContext({})) == pytest.approx(5.0)
    clock.t = t0 + 5.0
    th.join(WAIT)
    assert box["result"][0]["blinked"] is True and io.published[-1] == RED
    for bad in ({"robot": "rose", "what": "fly"}, {"robot": "Rose!", "what": "arm"}, {"robot": "rose"},
                {"robot": "rose", "what": "arm", "extra": 1}):
        with pytest.raises(RatsError) as e:
            run_action(m.actions["warn"], bad)
        assert e.value.code in (ErrorCode.SCHEMA, ErrorCode.MISSING_PARAM)


# ---- ArmMember.before_motion -----------------------------------------------------------------
def arm_member(**config):
    clock = FakeClock()
    arm = FakeArm(clock)
    return ArmMember("rose", io=arm.io(), config=config), arm


def test_motion_without_a_light_is_precondition_and_nothing_moves():
    m, arm = arm_member()
    for action in ("candle", "gripper_open"):
        with pytest.raises(RatsError) as e:
            m.actions[action].execute(FakeContext({}, member=m))
        assert e.value.code == ErrorCode.PRECONDITION and "signal light" in e.value.message
    assert arm.arm_commands == [] and arm.gripper_commands == []


def test_every_motion_is_announced_before_its_command():
    m, arm = arm_member()
    seen = []

    def warn(params):
        seen.append((params["robot"], params["what"], len(arm.arm_commands), len(arm.gripper_commands)))
        return {"state": RED, "waited": 0.0, "blinked": False}
    calls = {("signal_light", "warn"): warn}
    m.actions["candle"].execute(FakeContext({}, member=m, calls=calls))
    m.actions["gripper_open"].execute(FakeContext({}, member=m, calls=calls))
    m.actions["approach"].execute(FakeContext({"distance": -0.01}, member=m, calls=calls))
    assert seen[0] == ("rose", "arm", 0, 0) and seen[1] == ("rose", "gripper", 1, 0)
    # a linear motion is one motion: one warn before its first waypoint's command (2 × 5 mm here)
    n_before = len(arm.arm_commands)
    assert [s[1] for s in seen[2:]] == ["arm"] and seen[2][2] < n_before
    assert arm.arm_commands and arm.gripper_commands


def test_a_light_error_is_precondition_and_a_cancel_stays_aborted():
    m, arm = arm_member()

    def fail(params):
        raise RatsError(ErrorCode.HARDWARE, "the clock stopped")

    def cancel(params):
        raise RatsError(ErrorCode.ABORTED_BY_CORE, "canceled")
    for fn, code in ((fail, ErrorCode.PRECONDITION), (cancel, ErrorCode.ABORTED_BY_CORE)):
        with pytest.raises(RatsError) as e:
            m.actions["fold"].execute(FakeContext({}, member=m, calls={("signal_light", "warn"): fn}))
        assert e.value.code == code
    assert arm.arm_commands == []


def test_safe_state_moves_at_once_and_announces_itself_urgently():
    m, arm = arm_member()
    arm.q[:] = rats_ik.CANDLE
    m.safe_state()                                       # no runtime, no light: fold anyway
    assert arm.arm_commands and abs(arm.q - rats_ik.FOLD).max() < 0.01
    asked, release = [], threading.Event()

    def light_down(agent, action, params, timeout, ctx):   # a light that never answers
        asked.append((agent, action, params))
        release.wait(WAIT)
        raise RatsError(ErrorCode.TIMEOUT, "no answer")
    m.caller = light_down
    arm.q[:] = rats_ik.CANDLE
    n = len(arm.arm_commands)
    m.actions["safe"].execute(FakeContext({}, member=m))  # does not wait for the light
    assert len(arm.arm_commands) > n and abs(arm.q - rats_ik.FOLD).max() < 0.01
    assert wait_for(lambda: asked)
    assert asked == [("signal_light", "warn", {"robot": "rose", "what": "arm", "urgent": True})]
    release.set()


def test_an_urgent_warn_is_red_at_once_without_a_blink():
    light, clock, pub = make()
    settle_green(light, clock)
    r = light.warn("rose", "arm", urgent=True)
    assert r == {"state": RED, "waited": 0.0, "blinked": False} and light.episodes == 0
    clock.t += 2.1
    assert light.tick() == GREEN


def test_require_light_false_asks_nobody():
    m, arm = arm_member(require_light=False)
    ctx = FakeContext({}, member=m)
    m.actions["candle"].execute(ctx)
    assert ctx.call_log == [] and arm.arm_commands
