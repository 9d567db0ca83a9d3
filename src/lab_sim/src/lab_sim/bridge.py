"""The lab_sim node: one process owns the pybullet World and speaks, for /dummy and /rose, the
topics and services of youbot_driver_ros_interface (SPEC §3), plus /clock, ground truth and the
reset / place_object / inject_fault services (SPEC §10).

Driver semantics as upstream (lab_sim.commands): a joint's out-of-range setpoint is refused with
a warning while the command's other entries apply; wrong units are dropped, unknown joints and
later duplicates ignored; switchOffMotors releases the joints and the next command drives them
again; no cmd_vel timeout. Every entry not applied as sent is reported on
/<robot>/lab_sim/rejected; the rosout warnings are throttled per robot, topic, joint and reason.

Threading: ROS callbacks only validate and queue; the main loop (the only thread that touches
pybullet) applies queued commands, steps the physics, publishes. Services hand a job to the loop
and wait (bounded, wall time) for its answer.

Private parameters (all optional):
  ~config            lab file (default: lab_sim/config/lab.yaml)
  ~seed              int, seeds noise and random spawns (0)
  ~noise             bool, overrides lab.yaml noise.enabled
  ~real_time_factor  1 = real time, 0 = as fast as possible, X = X times real time (1.0)
  ~gui               bool, pybullet GUI instead of DIRECT (false)
  ~object_x, ~object_y   m in map, override the object's spawn position (unset / NaN = lab.yaml)
  ~object_yaw        rad in map, overrides the spawn yaw (unset / NaN = lab.yaml's)
  ~rose_x, ~rose_y, ~rose_yaw   Rose's start pose in map (m, rad; unset / NaN = lab.yaml's robots.rose.base)
  ~map_frame, ~odom_frame, ~base_frame   frame names (map, rose/odom, rose/base_footprint)
  ~joint_state_rate  Hz of joint_states, odom, base/joint_states, ground truth (50)
  ~clock_rate        Hz of /clock in sim time, at most 250 (100: every node with use_sim_time
                     receives each tick, so a lab of ten nodes at 3x real time gets 3000/s)
  ~log_throttle      s (wall) between two rosout lines about the same refusal (lab.yaml
                     driver.log_throttle, 5)
"""
import collections
import json
import math
import threading
import time

import numpy as np

from lab_sim import base as base_model
from lab_sim import commands
from lab_sim.lamp import Lamp
from lab_sim.world import FINGERS, ROBOTS, World, load_config, matrix_to_pos_quat

SERVICE_WAIT_S = 10.0  # wall-clock bound for a service waiting on the physics loop
# youbot_driver_ros_interface publishes the four wheels and four virtual caster joints
CASTER_NAMES = ("caster_joint_fl", "caster_joint_fr", "caster_joint_bl", "caster_joint_br")
FAULTS = ("stuck_joint", "dead_driver", "clear")


class Bridge:
    def __init__(self):
        import rospy
        import tf2_ros
        from brics_actuator.msg import JointPositions, JointVelocities
        from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
        from nav_msgs.msg import Odometry
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String
        from std_srvs.srv import Empty, EmptyResponse
        from lab_sim.srv import (InjectFault, InjectFaultResponse, PlaceObject, PlaceObjectResponse, Reset,
                                 ResetResponse)

        self.rospy = rospy
        self.msg = dict(JointState=JointState, PoseStamped=PoseStamped, Odometry=Odometry, Clock=Clock,
                        String=String, TransformStamped=TransformStamped)
        self.EmptyResponse = EmptyResponse
        p = rospy.get_param
        cfg_path = p("~config", "")
        self.seed = int(p("~seed", 0))
        noise = p("~noise", None)
        if isinstance(noise, str):
            noise = noise.strip().lower() in ("1", "true", "yes", "on")
        self.rtf = float(p("~real_time_factor", 1.0))
        if self.rtf < 0:
            rospy.logwarn("~real_time_factor %.3g < 0: using 0 (as fast as possible)", self.rtf)
            self.rtf = 0.0
        ox, oy = float(p("~object_x", float("nan"))), float(p("~object_y", float("nan")))
        object_xy = (ox, oy) if math.isfinite(ox) and math.isfinite(oy) else None
        if object_xy is None and (math.isfinite(ox) or math.isfinite(oy)):
            rospy.logwarn("lab_sim: ~object_x and ~object_y must both be given; using lab.yaml's spawn")
        oyaw = float(p("~object_yaw", float("nan")))
        lab = load_config(cfg_path or None)
        start = [float(p("~rose_" + k, float("nan"))) for k in ("x", "y", "yaw")]
        if all(math.isfinite(v) for v in start[:2]):
            old = lab["robots"]["rose"]["base"]
            lab["robots"]["rose"]["base"] = {"xyz": [start[0], start[1], 0.0],
                                             "yaw": start[2] if math.isfinite(start[2]) else float(old["yaw"])}
        elif any(math.isfinite(v) for v in start):
            rospy.logwarn("lab_sim: ~rose_x and ~rose_y must both be given; using lab.yaml's start pose")
        self.world = World(lab, seed=self.seed, noise=noise, gui=bool(p("~gui", False)),
                           object_xy=object_xy, object_yaw=oyaw if math.isfinite(oyaw) else None,
                           on_connect=self._init_renderer)
        cfg = self.world.config
        frames = cfg.get("frames", {})
        self.map_frame = p("~map_frame", frames.get("map", "map"))
        self.odom_frame = p("~odom_frame", frames.get("rose_odom", "rose/odom"))
        self.base_frame = p("~base_frame", frames.get("rose_base", "rose/base_footprint"))
        self.hawk_frame = frames.get("hawk", "hawk_rgb_optical_frame")
        self.js_period = 1.0 / max(1e-3, float(p("~joint_state_rate", 50.0)))
        self.clock_period = 1.0 / min(250.0, max(1e-3, float(p("~clock_rate", 100.0))))
        rose_cfg = cfg["robots"]["rose"]
        self.max_speed = float(rose_cfg.get("max_speed", 0.8))
        self.max_yaw_rate = float(rose_cfg.get("max_yaw_rate", 1.5))

        self.jobs = collections.deque()
        self.lock = threading.Lock()
        self.base_motors = {r: True for r in ROBOTS}
        self.limits = {}
        self.wheel_pos = [0.0] * 4
        self.wheel_vel = [0.0] * 4
        self.dead = {r: False for r in ROBOTS}   # fault injection: the robot's driver fell silent
        geo = self.world.geometry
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
        self.throttle = commands.Throttle(float(p("~log_throttle", (drv or {}).get("log_throttle", 5.0))))

        # queued (not synchronous) so that a slow /clock subscriber cannot stall the physics
        self.clock_pub = rospy.Publisher("/clock", Clock, queue_size=5)
        self.pubs = {}
        for r in ROBOTS:
            ns = "/" + r + "/"
            self.pubs[r] = {
                "js": [rospy.Publisher(ns + "arm_1/joint_states", JointState, queue_size=10),
                       rospy.Publisher(ns + "joint_states", JointState, queue_size=10)],
                "rejected": rospy.Publisher(ns + "lab_sim/rejected", String, queue_size=10),
                "gt": rospy.Publisher("/lab_sim/ground_truth/" + r, PoseStamped, queue_size=10),
            }
            rospy.Subscriber(ns + "arm_1/arm_controller/position_command", JointPositions,
                             self._on_arm_positions, callback_args=r, queue_size=10)
            rospy.Subscriber(ns + "arm_1/arm_controller/velocity_command", JointVelocities,
                             self._on_arm_velocities, callback_args=r, queue_size=10)
            rospy.Subscriber(ns + "arm_1/gripper_controller/position_command", JointPositions,
                             self._on_gripper_positions, callback_args=r, queue_size=10)
            services = [("arm_1/switchOnMotors", lambda rr: self._arm_motors(rr, True)),
                        ("arm_1/switchOffMotors", lambda rr: self._arm_motors(rr, False)),
                        ("reconnect", self._reconnect)]
            if r == "rose":   # Dummy is an arm without a base: its driver offers no base/*
                services += [("base/switchOnMotors", lambda rr: self._base_motors(rr, True)),
                             ("base/switchOffMotors", lambda rr: self._base_motors(rr, False))]
            for name, fn in services:
                rospy.Service(ns + name, Empty, self._empty_handler(r, name, fn))
        self.pubs["rose"]["odom"] = rospy.Publisher("/rose/odom", Odometry, queue_size=10)
        self.pubs["rose"]["base_js"] = rospy.Publisher("/rose/base/joint_states", JointState, queue_size=10)
        self.pubs["rose"]["contact"] = rospy.Publisher("/rose/lab_sim/contact", String, queue_size=10)
        self.gt_object = rospy.Publisher("/lab_sim/ground_truth/object", PoseStamped, queue_size=10)
        rospy.Subscriber("/rose/cmd_vel", Twist, self._on_cmd_vel, queue_size=10)
        # the signal light's lamp (lab_sim.lamp): the physics loop recolours it
        self.lamp = Lamp(self.world.client, cfg.get("lamp"))
        rospy.Subscriber("/signal_light/state", String, lambda m: self.lamp.set_state(m.data), queue_size=5)
        self.tf = tf2_ros.TransformBroadcaster()
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self._publish_static_tf()
        self.sensors = self._make_sensors()

        def reset_cb(req):
            ok, text = self._run_job(lambda: self._reset(req.seed))
            return ResetResponse(ok, text)

        def place_cb(req):
            ok, text = self._run_job(lambda: self.world.place_object(req.x, req.y, req.yaw))
            return PlaceObjectResponse(ok, text)
        def fault_cb(req):
            ok, text = self._run_job(lambda: self._inject_fault(req.robot, req.fault, req.joint))
            (rospy.loginfo if ok else rospy.logwarn)("lab_sim/inject_fault: %s", text)
            return InjectFaultResponse(ok, text)
        rospy.Service("/lab_sim/reset", Reset, reset_cb)
        rospy.Service("/lab_sim/place_object", PlaceObject, place_cb)
        rospy.Service("/lab_sim/inject_fault", InjectFault, fault_cb)
        rospy.loginfo("lab_sim: ready (seed %d, noise %s, real_time_factor %g, %d sensors)", self.seed,
                      self.world.noise_enabled, self.rtf, len(self.sensors))

    # -- sensors (lab_sim.sensors, the other half of the package) ----------------------------
    def _init_renderer(self, client):
        try:
            from lab_sim.sensors.camera import init_renderer
        except ImportError:
            return
        try:
            init_renderer(client)
        except Exception as e:  # noqa: BLE001 - fall back to pybullet's default renderer
            self.rospy.logwarn("lab_sim: renderer plugin not loaded: %s", e)

    def _make_sensors(self):
        try:
            from lab_sim.sensors import make_sensors
        except ImportError as e:
            self.rospy.logwarn("lab_sim: no sensors available (%s)", e)
            return []
        noise_cfg = dict(self.world.config.get("noise", {}))
        noise_cfg["enabled"] = self.world.noise_enabled
        try:
            return list(make_sensors(self.world, noise_cfg, np.random.default_rng(self.seed + 1)))
        except Exception as e:  # noqa: BLE001 - a sensor bug must not take the driver down
            self.rospy.logerr("lab_sim: sensors failed to start: %s", e)
            return []

    # -- callbacks: check, queue -------------------------------------------------------------
    def _report(self, robot, topic, refusal):
        """One entry not applied as sent: on /<robot>/lab_sim/rejected (every time) and on rosout
        (as the driver: a warning for units, limits, empty commands; debug for the entries it
        ignores silently), throttled per robot, topic, joint and reason."""
        refused = refusal.reason == commands.LIMIT
        doc = {"robot": robot, "topic": topic, "refused": refused, "reason": refusal.reason,
               "joint": refusal.joint, "message": refusal.message}
        self.pubs[robot]["rejected"].publish(self.msg["String"](json.dumps(doc)))
        quiet = self.throttle((robot, topic, refusal.joint, refusal.reason))
        if quiet is None:
            return
        more = " (%d more like it not logged)" % quiet if quiet else ""
        log = self.rospy.logwarn if refusal.reason in commands.WARNED else self.rospy.logdebug
        log("/%s/%s: %s%s", robot, topic, refusal.message, more)

    def _handle(self, robot, topic, verdict, apply):
        for r in verdict.refusals:
            self._report(robot, topic, r)
        if verdict.accepted:
            with self.lock:
                self.jobs.append((apply, verdict.accepted, None))

    def _on_arm_positions(self, msg, robot):
        if self.dead[robot]:
            return
        v = commands.check_positions(msg, self.arm_limits, commands.ARM_POSITION_UNIT, "arm position")
        self._handle(robot, "arm_1/arm_controller/position_command", v,
                     lambda vals: self.world.arms[robot].command_positions(vals))

    def _on_arm_velocities(self, msg, robot):
        if self.dead[robot]:
            return
        v = commands.check_velocities(msg, self.arm_limits, commands.ARM_VELOCITY_UNIT, "arm velocity")
        self._handle(robot, "arm_1/arm_controller/velocity_command", v,
                     lambda vals: self.world.arms[robot].command_velocities(vals))

    def _on_gripper_positions(self, msg, robot):
        if self.dead[robot]:
            return
        v = commands.check_positions(msg, self.grip_limits, commands.GRIPPER_POSITION_UNIT, "gripper position")
        self._handle(robot, "arm_1/gripper_controller/position_command", v,
                     lambda vals: self.world.arms[robot].command_positions(vals))

    def _on_cmd_vel(self, msg):
        if self.dead["rose"]:
            return
        twist, note = commands.check_twist(msg.linear.x, msg.linear.y, msg.angular.z,
                                           self.max_speed, self.max_yaw_rate)
        if twist is None:
            self._report("rose", "cmd_vel", commands.Refusal(None, commands.LIMIT, note))
            return
        if note:
            self._report("rose", "cmd_vel", commands.Refusal(None, commands.SATURATED, note))

        def drive(tw):
            # like setBaseVelocity after switchOffMotors: the next cmd_vel drives the wheels again
            self.base_motors["rose"] = True
            self.world.set_base_command(tw)
        with self.lock:
            self.jobs.append((drive, twist, None))

    def _empty_handler(self, robot, name, fn):
        def handler(_req):
            if self.dead[robot]:   # a dead driver answers nothing: the caller gets an error
                raise self.rospy.ServiceException("/%s driver is not responding" % robot)
            self._run_job(lambda: fn(robot))
            self.rospy.loginfo("/%s/%s called", robot, name)
            return self.EmptyResponse()
        return handler

    def _arm_motors(self, robot, on):
        self.world.arms[robot].set_motors(on)
        return True, ""

    def _base_motors(self, robot, on):
        # off: the wheels get current 0 (the kinematic base stops); on: velocity 0
        self.base_motors[robot] = on
        self.world.set_base_command((0.0, 0.0, 0.0))
        return True, ""

    def _inject_fault(self, robot, fault, joint):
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

    def _reset(self, seed):
        ok, text = self.world.reset(seed)
        self.wheel_pos = [0.0] * 4
        for r in ROBOTS:
            self.base_motors[r] = True
            self.dead[r] = False
        return ok, text

    def _run_job(self, fn):
        """Run fn() in the physics loop; wait (wall time, bounded) for its (ok, text). A job
        that raises answers (False, the error) — it did not succeed."""
        done = threading.Event()
        box = {}

        def job(_arg):
            try:
                box["result"] = fn()
            except Exception as e:
                box["result"] = (False, "lab_sim: %s" % e)
                raise  # _drain_jobs logs it
        with self.lock:
            self.jobs.append((job, None, done))
        if not done.wait(SERVICE_WAIT_S):
            return False, "lab_sim: physics loop did not answer within %.0f s" % SERVICE_WAIT_S
        res = box.get("result", (True, ""))
        return res if isinstance(res, tuple) else (True, "")

    def _drain_jobs(self):
        while True:
            with self.lock:
                if not self.jobs:
                    return
                fn, arg, done = self.jobs.popleft()
            try:
                fn(arg)
            except Exception as e:  # noqa: BLE001 - a bad job must not kill the loop
                self.rospy.logerr("lab_sim: command failed: %s", e)
            finally:
                if done is not None:
                    done.set()

    # -- publishing --------------------------------------------------------------------------
    def _stamp(self):
        return self.rospy.Time.from_sec(self.world.sim_time)

    def _tf_msg(self, parent, child, t, stamp):
        pos, q = matrix_to_pos_quat(t)
        m = self.msg["TransformStamped"]()
        m.header.stamp, m.header.frame_id, m.child_frame_id = stamp, parent, child
        m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = pos
        (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z,
         m.transform.rotation.w) = q
        return m

    def _publish_static_tf(self):
        stamp = self._stamp()
        self.static_tf.sendTransform([
            self._tf_msg(self.map_frame, self.hawk_frame, self.world.camera_pose("hawk"), stamp),
            self._tf_msg(self.map_frame, "dummy/arm_link_0", self.world.dummy_base_pose(), stamp)])

    def _pose_msg(self, pos, q, stamp):
        m = self.msg["PoseStamped"]()
        m.header.stamp, m.header.frame_id = stamp, self.map_frame
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = q
        return m

    def _publish_states(self):
        stamp = self._stamp()
        JointState = self.msg["JointState"]
        w = self.world
        for r in ROBOTS:
            if self.dead[r]:
                continue
            arm = w.arms[r]
            pos, vel, eff = arm.joint_positions()
            js = JointState()
            js.header.stamp = stamp
            js.name = arm.names + list(FINGERS)
            js.position, js.velocity, js.effort = pos, vel, eff
            for pub in self.pubs[r]["js"]:
                pub.publish(js)
        self._publish_ground_truth(stamp)
        if self.dead["rose"]:
            return
        # Rose's odometry (commanded velocity x time) and its tf
        x, y, yaw = w.odom.pose
        vx, vy, wz = w.odom.twist
        qz, qw = math.sin(yaw / 2), math.cos(yaw / 2)
        od = self.msg["Odometry"]()
        od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, self.odom_frame, self.base_frame
        od.pose.pose.position.x, od.pose.pose.position.y = x, y
        od.pose.pose.orientation.z, od.pose.pose.orientation.w = qz, qw
        od.twist.twist.linear.x, od.twist.twist.linear.y, od.twist.twist.angular.z = vx, vy, wz
        self.pubs["rose"]["odom"].publish(od)
        t = np.eye(4)
        t[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        t[:2, 3] = (x, y)
        self.tf.sendTransform(self._tf_msg(self.odom_frame, self.base_frame, t, stamp))
        bj = JointState()
        bj.header.stamp = stamp
        bj.name = list(base_model.WHEEL_NAMES) + list(CASTER_NAMES)
        bj.position = list(self.wheel_pos) + [0.0] * 4
        bj.velocity = list(self.wheel_vel) + [0.0] * 4
        self.pubs["rose"]["base_js"].publish(bj)

    def _publish_ground_truth(self, stamp):
        """Poses in map for tests and reports only (no RATS node reads them)."""
        w = self.world
        rx, ry, ryaw = w.rose_pose()
        self.pubs["rose"]["gt"].publish(self._pose_msg((rx, ry, 0.0), (0, 0, math.sin(ryaw / 2),
                                                                        math.cos(ryaw / 2)), stamp))
        pos, q = matrix_to_pos_quat(w.dummy_base_pose())
        self.pubs["dummy"]["gt"].publish(self._pose_msg(pos, q, stamp))
        pos, q = w.object_pose()
        self.gt_object.publish(self._pose_msg(pos, q, stamp))

    def _publish_events(self):
        for robot, text in self.world.events:
            self.rospy.logwarn("/%s: %s", robot, text)
            pub = self.pubs[robot].get("contact")
            if pub is not None:
                pub.publish(self.msg["String"](text))
        self.world.events = []

    # -- main loop ---------------------------------------------------------------------------
    def spin(self):
        rospy = self.rospy
        w = self.world
        Clock = self.msg["Clock"]
        self.own_clock = self._stop_clock_subscription()
        self.next_clock = self.next_js = w.sim_time
        self.wall0, self.sim0 = time.monotonic(), w.sim_time
        try:
            while not rospy.is_shutdown():
                try:
                    self._step_once(Clock)
                except rospy.ROSException:
                    if rospy.is_shutdown():  # publishers closed under us while shutting down
                        break
                    raise
        finally:
            w.close()

    def _stop_clock_subscription(self):
        """The simulator is the clock source: instead of receiving its own /clock (costly at
        several hundred messages per second), it sets rospy's time directly."""
        try:
            from rospy.impl import simtime
            if simtime._clock_sub is None:
                return False
            simtime._clock_sub.unregister()
            simtime._clock_sub = None
            return True
        except Exception as e:  # noqa: BLE001 - private rospy API: keep the subscription then
            self.rospy.logdebug("lab_sim: keeping the /clock subscription (%s)", e)
            return False

    def _step_once(self, Clock):
        """One physics step: queued commands, physics, the publications that are due, pacing."""
        rospy, w = self.rospy, self.world
        self._drain_jobs()
        w.step(1)
        self.lamp.step(w.sim_time)
        self.wheel_vel = base_model.wheel_velocities(w.odom.twist)
        self.wheel_pos = [p + v * w.dt for p, v in zip(self.wheel_pos, self.wheel_vel)]
        if w.events:
            self._publish_events()
        t = w.sim_time
        if t >= self.next_clock - 1e-9:
            now = rospy.Time.from_sec(t)
            self.clock_pub.publish(Clock(clock=now))
            if self.own_clock:
                rospy.rostime._set_rostime(now)
            self.next_clock += self.clock_period
            if self.next_clock < t:
                self.next_clock = t + self.clock_period
        if t >= self.next_js - 1e-9:
            self._publish_states()
            self.next_js += self.js_period
            if self.next_js < t:
                self.next_js = t + self.js_period
        for s in self.sensors:
            try:
                s.maybe_publish(t)
            except Exception as e:  # noqa: BLE001 - a sensor must not stop the physics
                rospy.logerr_throttle(5.0, "lab_sim: sensor failed: %s" % e)
        if self.rtf > 0:
            ahead = (t - self.sim0) / self.rtf - (time.monotonic() - self.wall0)
            if ahead > 0:
                time.sleep(ahead)
            elif ahead < -0.5:  # fell behind (slow machine): do not try to catch up
                self.wall0, self.sim0 = time.monotonic(), t


def main():
    import rospy
    rospy.init_node("lab_sim")
    try:
        bridge = Bridge()
    except Exception as e:  # noqa: BLE001 - say why the simulator cannot start, then exit
        rospy.logfatal("lab_sim: cannot start: %s", e)
        raise
    bridge.spin()
