"""The driver side of lab_sim without ROS: one :class:`Bridge` owns the pybullet World and does
for /dummy and /rose what youbot_driver_ros_interface does with their commands (SPEC §3, §10).
``lab_sim.ros_io`` wires it to the topics and services (the ``lab_sim`` node).

Driver semantics as upstream (lab_sim.commands): a joint's out-of-range setpoint is refused with
a warning while the command's other entries apply; wrong units are dropped, unknown joints and
later duplicates ignored; switchOffMotors releases the joints and the next command drives them
again; no cmd_vel timeout. Every entry not applied as sent goes to ``report`` (ros_io: on
/<robot>/lab_sim/rejected); the log lines about them are throttled per robot, topic, joint and
reason.

Threading: the command methods only validate and queue; :meth:`Bridge.step` (the only caller
that touches pybullet, the node's main loop) applies queued commands and steps the physics.
Services hand a job to the loop with :meth:`Bridge.run_job` and wait (bounded, wall time) for its
answer.
"""
import collections
import json
import math
import threading

from ros_helpers import params

from lab_sim import base as base_model
from lab_sim import commands
from lab_sim import trajectory
from lab_sim.arm import FINGERS
from lab_sim.world import ROBOTS, load_config

SERVICE_WAIT_S = 10.0  # wall-clock bound for a service waiting on the physics loop
# a youBot's mechanical stops lie beyond the driver's limits (its calibration stop is 1000 ticks out),
# lab_sim's stops on them, and pybullet's stop leaves a joint pressed against it up to ~1e-4 rad
# inside: a joint this close to a limit rests on the stop, where the real one would read beyond it
STOP_BAND = 1e-3           # rad
CALIBRATE_WAIT_S = 600.0   # wall-clock bound for arm_1/calibrate (1 rpm over up to 5.8 rad: ~60 s sim)
# youbot_driver_ros_interface publishes the four wheels and four virtual caster joints
CASTER_NAMES = ("caster_joint_fl", "caster_joint_fr", "caster_joint_bl", "caster_joint_br")
FAULTS = ("stuck_joint", "dead_driver", "clear")

# the lab_sim node's private parameters (lab_sim.ros_io reads them; sim.launch loads the same file)
PARAM_DEFAULTS = params.declared("lab_sim", "lab_sim")   # config/lab_sim.yaml: every ~param, its unit


def _flag(value):
    if value is None:
        return None
    if isinstance(value, str):
        return None if not value.strip() else value.strip().lower() in ("1", "true", "yes", "on")
    return bool(value)


def world_options(params, warn):
    """(lab config dict, World keyword arguments, real-time factor) from the node's parameters
    (PARAM_DEFAULTS' keys); ``warn(text)`` hears about ignored or corrected values."""
    rtf = float(params["real_time_factor"])
    if rtf < 0:
        warn("~real_time_factor %.3g < 0: using 0 (as fast as possible)" % rtf)
        rtf = 0.0
    ox, oy = float(params["object_x"]), float(params["object_y"])
    object_xy = (ox, oy) if math.isfinite(ox) and math.isfinite(oy) else None
    if object_xy is None and (math.isfinite(ox) or math.isfinite(oy)):
        warn("lab_sim: ~object_x and ~object_y must both be given; using lab.yaml's spawn")
    oyaw = float(params["object_yaw"])
    lab = load_config(params["config"] or None)
    start = [float(params["rose_" + k]) for k in ("x", "y", "yaw")]
    if all(math.isfinite(v) for v in start[:2]):
        old = lab["robots"]["rose"]["base"]
        lab["robots"]["rose"]["base"] = {"xyz": [start[0], start[1], 0.0],
                                         "yaw": start[2] if math.isfinite(start[2]) else float(old["yaw"])}
    elif any(math.isfinite(v) for v in start):
        warn("lab_sim: ~rose_x and ~rose_y must both be given; using lab.yaml's start pose")
    kwargs = dict(seed=int(params["seed"]), noise=_flag(params["noise"]), gui=bool(params["gui"]),
                  object_xy=object_xy, object_yaw=oyaw if math.isfinite(oyaw) else None)
    return lab, kwargs, rtf


class DriverDead(Exception):
    """A fault-injected dead driver: it answers no service call."""


class Bridge:
    """Commands in, physics steps, states out - for one World.

    ``report(robot, topic, doc_json)``: an entry not applied as sent (every time);
    ``log(level, text)`` with level "debug" | "info" | "warn" | "error": rosconsole's lines."""

    def __init__(self, world, report, log, log_throttle=None, lamp=None):
        self.world = world
        self.lamp = lamp
        self._report_fn = report
        self.log = log
        cfg = world.config
        rose_cfg = cfg["robots"]["rose"]
        self.max_speed = float(rose_cfg.get("max_speed", 0.8))
        self.max_yaw_rate = float(rose_cfg.get("max_yaw_rate", 1.5))
        self.jobs = collections.deque()
        self.lock = threading.Lock()
        self.base_motors = {r: True for r in ROBOTS}
        self.wheel_pos = [0.0] * 4
        self.wheel_vel = [0.0] * 4
        self.dead = {r: False for r in ROBOTS}   # fault injection: the robot's driver fell silent
        geo = world.geometry
        drv = cfg.get("driver")
        if drv:   # the driver's own figures (youbot-manipulator.cfg), as on the robot
            self.arm_limits = commands.driver_limits(drv, vmax=float(geo["velocity_limit"]))
            self.grip_limits = commands.gripper_limits(drv, FINGERS)
        else:     # a lab file without a driver section: the geometry's limits, strict
            arm_lim = {j["name"]: (float(j["lower"]), float(j["upper"])) for j in geo["joints"]}
            self.arm_limits = commands.JointLimits(arm_lim, vmax=float(geo["velocity_limit"]))
            grip = geo["gripper"]["travel"]
            self.grip_limits = commands.JointLimits({f: (float(grip[0]), float(grip[1])) for f in FINGERS},
                                                    strict=False)
        self.encoders = {n: (j["gear_ratio"], j["encoder_ticks_per_round"])
                         for n, j in ((drv or {}).get("joints") or {}).items()}
        self.calibrated = {r: threading.Event() for r in ROBOTS}
        if log_throttle is None or log_throttle < 0:
            log_throttle = (drv or {}).get("log_throttle", 5.0)
        self.throttle = commands.Throttle(float(log_throttle))

    # -- commands: check, queue --------------------------------------------------------------
    def report(self, robot, topic, refusal):
        """One entry not applied as sent: to ``report`` (every time) and to the log (as the
        driver: a warning for units, limits, empty commands; debug for the entries it ignores
        silently), throttled per robot, topic, joint and reason."""
        refused = refusal.reason == commands.LIMIT
        doc = {"robot": robot, "topic": topic, "refused": refused, "reason": refusal.reason,
               "joint": refusal.joint, "message": refusal.message}
        self._report_fn(robot, topic, json.dumps(doc))
        quiet = self.throttle((robot, topic, refusal.joint, refusal.reason))
        if quiet is None:
            return
        more = " (%d more like it not logged)" % quiet if quiet else ""
        self.log("warn" if refusal.reason in commands.WARNED else "debug",
                 "/%s/%s: %s%s" % (robot, topic, refusal.message, more))

    def _handle(self, robot, topic, verdict, apply):
        for r in verdict.refusals:
            self.report(robot, topic, r)
        if verdict.accepted:
            with self.lock:
                self.jobs.append((apply, verdict.accepted, None))

    def _command(self, robot, topic, check, limits, unit, kind, msg, apply):
        """Check one brics command as the driver does; queue what it accepts for ``apply``."""
        if self.dead[robot]:
            return
        self._handle(robot, topic, check(msg, limits, unit, kind), lambda vals: apply(self.world.arms[robot], vals))

    def arm_positions(self, robot, msg):
        """brics_actuator/JointPositions (or alike) for the arm of ``robot``."""
        self._command(robot, "arm_1/arm_controller/position_command", commands.check_positions, self.arm_limits,
                      commands.ARM_POSITION_UNIT, "arm position", msg, lambda arm, v: arm.command_positions(v))

    def arm_velocities(self, robot, msg):
        """brics_actuator/JointVelocities (or alike) for the arm of ``robot``."""
        self._command(robot, "arm_1/arm_controller/velocity_command", commands.check_velocities, self.arm_limits,
                      commands.ARM_VELOCITY_UNIT, "arm velocity", msg, lambda arm, v: arm.command_velocities(v))

    def gripper_positions(self, robot, msg):
        """brics_actuator/JointPositions (or alike) for the fingers of ``robot``."""
        self._command(robot, "arm_1/gripper_controller/position_command", commands.check_positions,
                      self.grip_limits, commands.GRIPPER_POSITION_UNIT, "gripper position", msg,
                      lambda arm, v: arm.command_positions(v))

    def cmd_vel(self, vx, vy, wz):
        """Rose's base twist (m/s, m/s, rad/s in her base frame)."""
        if self.dead["rose"]:
            return
        twist, note = commands.check_twist(vx, vy, wz, self.max_speed, self.max_yaw_rate)
        if twist is None:
            self.report("rose", "cmd_vel", commands.Refusal(None, commands.LIMIT, note))
            return
        if note:
            self.report("rose", "cmd_vel", commands.Refusal(None, commands.SATURATED, note))

        def drive(tw):
            # like setBaseVelocity after switchOffMotors: the next cmd_vel drives the wheels again
            self.base_motors["rose"] = True
            self.world.set_base_command(tw)
        with self.lock:
            self.jobs.append((drive, twist, None))

    def empty_services(self, robot):
        """[(name, fn(robot) -> (ok, text))] of the std_srvs/Empty services of ``robot``'s driver."""
        services = [("arm_1/switchOnMotors", lambda rr: self._arm_motors(rr, True)),
                    ("arm_1/switchOffMotors", lambda rr: self._arm_motors(rr, False)),
                    ("arm_1/calibrate", self._calibrate),
                    ("reconnect", self._reconnect)]
        if robot == "rose":   # Dummy is an arm without a base: its driver offers no base/*
            services += [("base/switchOnMotors", lambda rr: self._base_motors(rr, True)),
                         ("base/switchOffMotors", lambda rr: self._base_motors(rr, False))]
        return services

    def call_empty(self, robot, name, fn):
        """One driver service call, run in the physics loop; DriverDead if the driver is dead.
        Returns (ok, text): not ok is the driver's service returning false (a warning here, the
        caller's call fails)."""
        if self.dead[robot]:   # a dead driver answers nothing: the caller gets an error
            raise DriverDead("/%s driver is not responding" % robot)
        self.log("info", "/%s/%s called" % (robot, name))
        res = self.run_job(lambda: fn(robot))
        ok, text = res[0], res[1]
        if ok and len(res) > 2:      # a service that lasts several steps: wait here for its end
            ok, text = res[2]()
        if not ok:
            self.log("warn", "/%s/%s: %s" % (robot, name, text))
        return ok, text

    def sensed_angles(self, robot):
        """The arm joints' angles as the driver senses them: whole encoder ticks (the raw reading
        for a lab file without a driver section)."""
        arm = self.world.arms[robot]
        q = arm.joint_positions()[0][:len(arm.names)]
        return [commands.encoder_angle(v, *self.encoders[n]) if n in self.encoders else v
                for n, v in zip(arm.names, q)]

    def _arm_motors(self, robot, on):
        """switchOnMotors as upstream: the sensed angles become the joints' setpoints, and a
        setpoint not strictly inside a joint's limits (a joint on or beyond its limit) throws in
        JointLimitMonitor::checkLimitsPositionControl: "Cannot switch on the arm motors", the
        service fails and the motors stay as they were."""
        arm = self.world.arms[robot]
        if on:
            for name, a in zip(arm.names, self.sensed_angles(robot)):
                lo, hi = self.arm_limits.limits[name]
                if not self.arm_limits.inside(name, a) or min(a - lo, hi - a) < STOP_BAND:
                    return False, ("Cannot switch on the arm motors: The setpoint angle for joint %s is out of "
                                   "range. The valid range is between %.9g and %.9g and it  is: %.9g"
                                   % (name, lo, hi, a))
        arm.set_motors(on)
        return True, ""

    def _calibrate(self, robot):
        """arm_1/calibrate (calibrateManipulator(true)): the joints turn slowly to their calibration
        stops and are released there (lab_sim.arm.Arm.calibrate); the call returns when all are."""
        self.calibrated[robot].clear()
        self.world.arms[robot].calibrate()

        def wait():
            if self.calibrated[robot].wait(CALIBRATE_WAIT_S):
                return True, ""
            return False, "Cannot calibrate the arm: not done within %.0f s" % CALIBRATE_WAIT_S
        return True, "", wait

    # -- arm_1/arm_controller/follow_joint_trajectory (lab_sim.trajectory; ros_io: the action) --
    def follow_trajectory(self, robot, joint_names, points):
        """A FollowJointTrajectory goal's trajectory for ``robot``: (False, reason) if the driver
        rejects it, else (True, warnings) once the arm's controllers have it."""
        arm = self.world.arms[robot]
        reason = trajectory.check_goal(list(joint_names), points, arm.names)
        if reason is not None:
            self.log("error", "/%s/arm_1/arm_controller/follow_joint_trajectory: %s" % (robot, reason))
            return False, reason
        pts = trajectory.goal_points(points)
        ok, refused = self.run_job(lambda: (True, arm.follow_trajectory(pts)))
        if not ok:
            return False, refused
        for name, why in refused:
            self.log("warn", "Cannot set trajectory for joint %s: %s" % (name, why))
        return True, refused

    def cancel_trajectory(self, robot):
        return self.run_job(lambda: (self.world.arms[robot].cancel_trajectory(), (True, ""))[1])

    def trajectory_done(self, robot):
        """True once no joint of ``robot``'s arm runs a trajectory (the driver's success check)."""
        return not self.world.arms[robot].trajectory_active()

    def _base_motors(self, robot, on):
        # off: the wheels get current 0 (the kinematic base stops); on: velocity 0
        self.base_motors[robot] = on
        self.world.set_base_command((0.0, 0.0, 0.0))
        return True, ""

    def inject_fault(self, robot, fault, joint):
        """lab_sim/inject_fault: stuck_joint (joint), dead_driver or clear for one robot."""
        if robot not in ROBOTS:
            return False, "no robot %r (have %s)" % (robot, ", ".join(ROBOTS))
        if fault not in FAULTS:
            return False, "no fault %r (have %s)" % (fault, ", ".join(FAULTS))
        arm = self.world.arms[robot]
        if fault == "clear":
            arm.clear_faults()
            self.dead[robot] = False
            return True, "%s: faults cleared" % robot
        if fault == "dead_driver":
            self.dead[robot] = True
            if robot == "rose":
                self.world.set_base_command((0.0, 0.0, 0.0))
            return True, "%s: driver dead (silent, ignores commands) until cleared" % robot
        try:
            arm.stick(joint)
        except KeyError as e:
            return False, "%s: %s" % (robot, e.args[0])
        return True, "%s: %s stuck until cleared" % (robot, joint)

    def _reconnect(self, robot):
        # like the driver's reconnect: motors on, hold where the arm is, base stopped
        self.world.arms[robot].set_motors(True)
        self.base_motors[robot] = True
        if robot == "rose":
            self.world.set_base_command((0.0, 0.0, 0.0))
        return True, ""

    def reset(self, seed):
        ok, text = self.world.reset(seed)
        self.wheel_pos = [0.0] * 4
        for r in ROBOTS:
            self.base_motors[r] = True
            self.dead[r] = False
        return ok, text

    def run_job(self, fn, wait_s=SERVICE_WAIT_S):
        """Run fn() in the physics loop; wait (wall time, at most ``wait_s``) for its (ok, text).
        A job that raises answers (False, the error) - it did not succeed."""
        done = threading.Event()
        box = {}

        def job(_arg):
            try:
                box["result"] = fn()
            except Exception as e:
                box["result"] = (False, "lab_sim: %s" % e)
                raise  # drain_jobs logs it
        with self.lock:
            self.jobs.append((job, None, done))
        if not done.wait(wait_s):
            return False, "lab_sim: physics loop did not answer within %.0f s" % wait_s
        res = box.get("result", (True, ""))
        return res if isinstance(res, tuple) else (True, "")

    def drain_jobs(self):
        while True:
            with self.lock:
                if not self.jobs:
                    return
                fn, arg, done = self.jobs.popleft()
            try:
                fn(arg)
            except Exception as e:  # noqa: BLE001 - a bad job must not kill the loop
                self.log("error", "lab_sim: command failed: %s" % e)
            finally:
                if done is not None:
                    done.set()

    # -- the physics loop --------------------------------------------------------------------
    def step(self):
        """Queued commands, one physics step, the lamp, the wheels; returns the World's contact
        events [(robot, text)] of this step (and clears them)."""
        w = self.world
        self.drain_jobs()
        calibrating = [r for r in ROBOTS if w.arms[r].calibrating is not None]
        w.step(1)
        for r in calibrating:
            if w.arms[r].calibrating is None:
                self.calibrated[r].set()
        if self.lamp is not None:
            self.lamp.step(w.sim_time)
        self.wheel_vel = base_model.wheel_velocities(w.odom.twist)
        self.wheel_pos = [p + v * w.dt for p, v in zip(self.wheel_pos, self.wheel_vel)]
        events, w.events = list(w.events), []
        return events

    # -- states (the publications' content) --------------------------------------------------
    def joint_states(self, robot):
        """(names, positions, velocities, efforts) of ``robot``'s arm and fingers, driver
        convention; None while its driver is dead."""
        if self.dead[robot]:
            return None
        arm = self.world.arms[robot]
        pos, vel, eff = arm.joint_positions()
        return arm.names + list(FINGERS), pos, vel, eff

    def odometry(self):
        """Rose's odometry ((x, y, yaw), (vx, vy, wz)): commanded velocity x time, in her odom
        frame; None while her driver is dead."""
        if self.dead["rose"]:
            return None
        return tuple(self.world.odom.pose), tuple(self.world.odom.twist)

    def wheel_states(self):
        """(names, positions, velocities) of Rose's wheels and the driver's four caster joints."""
        return (list(base_model.WHEEL_NAMES) + list(CASTER_NAMES), list(self.wheel_pos) + [0.0] * 4,
                list(self.wheel_vel) + [0.0] * 4)
