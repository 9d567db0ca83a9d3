"""lab_sim.bridge without ROS and without pybullet: the driver's command rules, faults and the
node's parameters, on a fake World (the physics is test_world's, test_arm_sim's and the rostests' business)."""
import copy
import json
import math

import pytest

from lab_sim import bridge as B
from lab_sim import commands
from youbot_lab_description import urdf
from lab_sim.world import default_config_path, load_config


class Value:
    def __init__(self, joint_uri, value, unit):
        self.joint_uri, self.value, self.unit = joint_uri, value, unit


class Msg:
    def __init__(self, entries):
        self.positions = self.velocities = entries


class FakeArm:
    names = ["arm_joint_%d" % i for i in range(1, 6)]
    calibrating = None

    def __init__(self):
        self.positions, self.motors, self.stuck = [], True, []
        self.q = [0.1, 0.1, -0.1, 0.1, 0.2]

    def command_positions(self, vals):
        self.positions.append(dict(vals))

    def set_motors(self, on):
        self.motors = on

    def stick(self, joint):
        if joint not in self.names:
            raise KeyError("no joint %r" % joint)
        self.stuck.append(joint)

    def clear_faults(self):
        self.stuck = []

    def joint_positions(self):
        return list(self.q) + [0.0, 0.0], [0.0] * 7, [0.0] * 7


class FakeOdom:
    pose, twist = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)


LAB_PATH = default_config_path()     # looked up once: rospkg's lookup is slow under load
LAB, GEOMETRY = load_config(LAB_PATH), urdf.load_geometry()


class FakeWorld:
    def __init__(self):
        self.config = copy.deepcopy(LAB)
        self.geometry = GEOMETRY
        self.arms = {"dummy": FakeArm(), "rose": FakeArm()}
        self.base_commands, self.sim_time, self.dt, self.events, self.odom = [], 0.0, 0.01, [], FakeOdom()

    def set_base_command(self, twist):
        self.base_commands.append(tuple(twist))

    def step(self, n):
        self.sim_time += n * self.dt


@pytest.fixture
def bridge():
    reports, logs = [], []
    b = B.Bridge(FakeWorld(), lambda robot, topic, doc: reports.append((robot, topic, json.loads(doc))),
                 lambda level, text: logs.append((level, text)))
    b.reports, b.logs = reports, logs
    return b


def test_a_refused_joint_is_reported_and_the_others_apply(bridge):
    msg = Msg([Value("arm_joint_1", 1.0, "rad"), Value("arm_joint_2", 9.0, "rad"), Value("arm_joint_3", -1.0, "deg")])
    bridge.arm_positions("dummy", msg)
    reasons = {d["joint"]: (d["reason"], d["refused"]) for _, _, d in bridge.reports}
    assert reasons == {"arm_joint_2": ("limit", True), "arm_joint_3": ("unit", False)}
    assert all(level == "warn" for level, _ in bridge.logs)
    bridge.step()                                   # the physics loop applies what was accepted
    assert bridge.world.arms["dummy"].positions == [{"arm_joint_1": 1.0}]


def test_a_dead_driver_ignores_commands_and_answers_no_service(bridge):
    assert bridge.run_job(lambda: bridge.inject_fault("rose", "nope", ""), wait_s=0.01)[0] is False  # loop not running
    bridge.drain_jobs()
    ok, text = bridge.inject_fault("rose", "dead_driver", "")
    assert ok and "dead" in text
    assert bridge.joint_states("rose") is None and bridge.odometry() is None
    bridge.cmd_vel(0.1, 0.0, 0.0)
    bridge.step()
    assert bridge.world.base_commands == [(0.0, 0.0, 0.0)]    # only the fault's stop
    with pytest.raises(B.DriverDead):
        bridge.call_empty("rose", "reconnect", lambda r: (True, ""))
    assert bridge.inject_fault("rose", "clear", "")[0] and bridge.joint_states("rose") is not None


def test_faults_name_what_is_wrong(bridge):
    assert "no robot 'kate'" in bridge.inject_fault("kate", "clear", "")[1]
    assert "no fault 'melt'" in bridge.inject_fault("dummy", "melt", "")[1]
    ok, text = bridge.inject_fault("dummy", "stuck_joint", "arm_joint_9")
    assert not ok and "arm_joint_9" in text


def test_cmd_vel_beyond_the_base_speed_saturates_with_a_report(bridge):
    bridge.cmd_vel(5.0, 0.0, 0.0)
    bridge.step()
    assert [d["reason"] for _, _, d in bridge.reports] == ["saturated"]
    assert math.hypot(*bridge.world.base_commands[-1][:2]) <= bridge.max_speed + 1e-9


def test_world_options_from_the_node_params():
    warnings = []
    p = dict(B.PARAM_DEFAULTS, config=LAB_PATH, object_x=1.0, rose_x=2.0, rose_y=1.5, real_time_factor=-1.0, noise="false")
    lab, kw, rtf = B.world_options(p, warnings.append)
    assert rtf == 0.0 and kw["object_xy"] is None and kw["noise"] is False
    assert lab["robots"]["rose"]["base"]["xyz"][:2] == [2.0, 1.5]
    assert len(warnings) == 2 and "object_y" in warnings[1]
    assert B.world_options(dict(B.PARAM_DEFAULTS, config=LAB_PATH), warnings.append)[1]["noise"] is None  # lab.yaml's


def test_switch_on_with_a_joint_on_its_limit_fails_as_upstream(bridge):
    """switchOnMotors makes the sensed angles the setpoints; one not strictly inside its limits
    (YouBotOODLWrapper::switchOnArmMotorsCallback, JointLimitMonitor) fails the call, motors as
    they were."""
    arm = bridge.world.arms["dummy"]
    arm.motors = False
    lo2 = bridge.arm_limits.limits["arm_joint_2"][0]
    for q2 in (lo2, lo2 + 1e-6, lo2 + 5e-4, lo2 - 0.01):   # on the limit / its stop, beyond it
        arm.q[1] = q2
        ok, text = bridge._arm_motors("dummy", True)
        assert not ok and "Cannot switch on the arm motors" in text and "arm_joint_2" in text, (q2, text)
        assert arm.motors is False
    arm.q[1] = lo2 + 0.01                          # clear of it: switches on
    assert bridge._arm_motors("dummy", True) == (True, "") and arm.motors is True


def test_a_failing_driver_service_reports_and_warns(bridge):
    import threading
    stop = threading.Event()

    def physics_loop():
        while not stop.is_set():
            bridge.drain_jobs()
            stop.wait(0.001)
    loop = threading.Thread(target=physics_loop)
    loop.start()
    try:
        ok, text = bridge.call_empty("dummy", "arm_1/switchOnMotors", lambda r: (False, "Cannot switch on"))
    finally:
        stop.set()
        loop.join()
    assert (ok, text) == (False, "Cannot switch on")
    assert ("warn", "/dummy/arm_1/switchOnMotors: Cannot switch on") in bridge.logs


def test_encoder_angle_is_whole_ticks():
    tick = 2 * math.pi / 4000 / 156
    assert commands.encoder_angle(3 * tick + 0.4 * tick, [1, 156], 4000) == pytest.approx(3 * tick)
    assert commands.encoder_angle(-2.6 * tick, [1, 156], 4000) == pytest.approx(-3 * tick)
