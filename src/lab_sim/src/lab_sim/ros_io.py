"""The ROS side of lab_sim: the ``lab_sim`` node. One process owns the pybullet World (through
the ROS-free :class:`lab_sim.bridge.Bridge`) and speaks, for /dummy and /rose, the topics and
services of youbot_driver_ros_interface (SPEC §3), plus /clock, ground truth, the lamp's state
and the reset / place_object / place_object_by_hand / inject_fault services (SPEC §10; by hand =
with lab.yaml's seeded object.hand_placement_error, as a person puts the object on a mark); the
sensors (lab_sim.sensors) publish the clouds and the scan.

Threading: ROS callbacks only hand commands to the Bridge (which validates and queues them); the
main loop (the only thread that touches pybullet) steps the Bridge and publishes. Services hand
a job to the loop and wait (bounded, wall time) for its answer.

Private parameters: :data:`lab_sim.bridge.PARAM_DEFAULTS` (typed by them; sim.launch loads
config/lab_sim.yaml, units there):
  ~config            lab file (default: lab_sim/config/lab.yaml)
  ~seed              int, seeds noise and random spawns (0)
  ~noise             bool, overrides lab.yaml noise.enabled
  ~real_time_factor  1 = real time, 0 = as fast as possible, X = X times real time (1.0)
  ~gui               bool, pybullet GUI instead of DIRECT (false)
  ~object_x, ~object_y   m in map, override the object's spawn position (unset / NaN = lab.yaml)
  ~object_yaw        rad in map, overrides the spawn yaw (unset / NaN = lab.yaml's)
  ~rose_x, ~rose_y, ~rose_yaw   Rose's start pose in map (m, rad; unset / NaN = lab.yaml's robots.rose.base)
  ~map_frame, ~odom_frame, ~base_frame   frame names ("" = lab.yaml's frames: map, rose/odom,
                     rose/base_footprint)
  ~joint_state_rate  Hz of joint_states, odom, base/joint_states, ground truth (50)
  ~clock_rate        Hz of /clock in sim time, at most 250 (50: every node with use_sim_time
                     receives each tick, so a lab of ten nodes at 3x real time gets 1500/s; an
                     idle rospy node pays ~1.3 % of a core per 100 ticks a wall second)
  ~publish_queued    bool: rospy's queued publishers for the state topics instead of writing them
                     in the physics loop (false; see config/lab_sim.yaml)
  ~log_throttle      s (wall) between two rosout lines about the same refusal (< 0 = lab.yaml's
                     driver.log_throttle, 5)
"""
import logging
import math
import time
import warnings

import actionlib
import numpy as np
import rospy
import tf2_ros
from brics_actuator.msg import JointPositions, JointVelocities
from control_msgs.msg import FollowJointTrajectoryAction, FollowJointTrajectoryResult
from geometry_msgs.msg import PoseStamped, TransformStamped, Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Empty, EmptyResponse
from tf2_msgs.msg import TFMessage

from ros_helpers.ros_io import load_params
from ros_helpers.transforms import matrix_to_quat

from lab_sim.bridge import PARAM_DEFAULTS, Bridge, DriverDead, world_options
from lab_sim.lamp import Lamp
from lab_sim.sensors.camera import init_renderer
from lab_sim.sensors.ros_io import make_sensors
from lab_sim.srv import InjectFault, InjectFaultResponse, PlaceObject, PlaceObjectResponse, Reset, ResetResponse
from lab_sim.world import ROBOTS, World


def _state_publisher(queued):
    """make(topic, type): a Publisher queued as rospy's are (queue_size 10: a thread per subscriber
    connection, a slow reader loses messages) or, with ``queued`` false, one that writes each
    message in the caller's thread (no hand-over per message and subscriber: ~3x less time a
    message when the machine is loaded; a reader that stops reading pauses the caller once its
    socket buffer is full)."""
    def make(topic, msg_type):
        if queued:
            return rospy.Publisher(topic, msg_type, queue_size=10)
        with warnings.catch_warnings():   # rospy warns on queue_size=None, which is the choice here
            warnings.simplefilter("ignore", SyntaxWarning)
            return rospy.Publisher(topic, msg_type, queue_size=None)
    return make


_LOG = {"debug": rospy.logdebug, "info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}


def _log(level, text):
    _LOG[level]("%s", text)


def _yaw_quat(yaw):
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)



class RosconsoleHandler(logging.Handler):
    """Forwards the ROS-free modules' ``logging`` records (the "lab_sim" logger) to rosconsole."""

    def emit(self, record):
        log = rospy.logerr if record.levelno >= logging.ERROR else (
            rospy.logwarn if record.levelno >= logging.WARNING else rospy.loginfo)
        log("%s", self.format(record))


def forward_logging_to_rosconsole(name="lab_sim"):
    logger = logging.getLogger(name)
    if not any(isinstance(h, RosconsoleHandler) for h in logger.handlers):
        logger.addHandler(RosconsoleHandler())
    logger.setLevel(logging.INFO)

class RosBridge:
    def __init__(self):
        params = load_params(PARAM_DEFAULTS)
        lab, kwargs, self.rtf = world_options(params, rospy.logwarn)
        self.seed = kwargs["seed"]
        self.world = World(lab, on_connect=self._init_renderer, **kwargs)
        cfg = self.world.config
        frames = cfg.get("frames", {})
        self.map_frame = params["map_frame"] or frames.get("map", "map")
        self.odom_frame = params["odom_frame"] or frames.get("rose_odom", "rose/odom")
        self.base_frame = params["base_frame"] or frames.get("rose_base", "rose/base_footprint")
        self.hawk_frame = frames.get("hawk", "hawk_rgb_optical_frame")
        self.js_period = 1.0 / max(1e-3, params["joint_state_rate"])
        self.clock_period = 1.0 / min(250.0, max(1e-3, params["clock_rate"]))
        # the signal light's lamp (lab_sim.lamp): the physics loop recolours it
        self.bridge = Bridge(self.world, self._publish_rejected, _log, params["log_throttle"],
                             lamp=Lamp(self.world.client, cfg.get("lamp")))
        b = self.bridge

        # the state topics (50 Hz sim each, /clock to every node): written in this loop, or queued
        # (rospy hands every message to a thread per subscriber; ~publish_queued)
        state_pub = _state_publisher(params["publish_queued"])
        self.clock_pub = state_pub("/clock", Clock)
        self.pubs = {}
        for r in ROBOTS:
            ns = "/" + r + "/"
            self.pubs[r] = {
                "js": [state_pub(ns + "arm_1/joint_states", JointState), state_pub(ns + "joint_states", JointState)],
                "rejected": rospy.Publisher(ns + "lab_sim/rejected", String, queue_size=10),
                "gt": state_pub("/lab_sim/ground_truth/" + r, PoseStamped),
            }
            rospy.Subscriber(ns + "arm_1/arm_controller/position_command", JointPositions,
                             lambda m, rr: b.arm_positions(rr, m), callback_args=r, queue_size=10)
            rospy.Subscriber(ns + "arm_1/arm_controller/velocity_command", JointVelocities,
                             lambda m, rr: b.arm_velocities(rr, m), callback_args=r, queue_size=10)
            rospy.Subscriber(ns + "arm_1/gripper_controller/position_command", JointPositions,
                             lambda m, rr: b.gripper_positions(rr, m), callback_args=r, queue_size=10)
            for name, fn in b.empty_services(r):
                rospy.Service(ns + name, Empty, self._empty_handler(r, name, fn))
        self._trajectory_servers()
        self.pubs["rose"]["odom"] = state_pub("/rose/odom", Odometry)
        self.pubs["rose"]["base_js"] = state_pub("/rose/base/joint_states", JointState)
        self.pubs["rose"]["contact"] = rospy.Publisher("/rose/lab_sim/contact", String, queue_size=10)
        self.gt_object = state_pub("/lab_sim/ground_truth/object", PoseStamped)
        rospy.Subscriber("/rose/cmd_vel", Twist, lambda m: b.cmd_vel(m.linear.x, m.linear.y, m.angular.z),
                         queue_size=10)
        rospy.Subscriber("/signal_light/state", String, lambda m: b.lamp.set_state(m.data), queue_size=5)
        self.tf_pub = state_pub("/tf", TFMessage)   # what tf2_ros.TransformBroadcaster sends, unqueued if asked
        self.static_tf = tf2_ros.StaticTransformBroadcaster()
        self._publish_static_tf()
        self.sensors = self._make_sensors()

        def reset_cb(req):
            return ResetResponse(*b.run_job(lambda: b.reset(req.seed)))

        def place_cb(req):
            return PlaceObjectResponse(*b.run_job(lambda: self.world.place_object(req.x, req.y, req.yaw)))

        def place_by_hand_cb(req):
            return PlaceObjectResponse(*b.run_job(lambda: self.world.place_object_by_hand(req.x, req.y, req.yaw)))

        def fault_cb(req):
            ok, text = b.run_job(lambda: b.inject_fault(req.robot, req.fault, req.joint))
            (rospy.loginfo if ok else rospy.logwarn)("lab_sim/inject_fault: %s", text)
            return InjectFaultResponse(ok, text)
        rospy.Service("/lab_sim/reset", Reset, reset_cb)
        rospy.Service("/lab_sim/place_object", PlaceObject, place_cb)
        rospy.Service("/lab_sim/place_object_by_hand", PlaceObject, place_by_hand_cb)
        rospy.Service("/lab_sim/inject_fault", InjectFault, fault_cb)
        rospy.loginfo("lab_sim: ready (seed %d, noise %s, real_time_factor %g, %d sensors)", self.seed,
                      self.world.noise_enabled, self.rtf, len(self.sensors))

    # -- sensors (lab_sim.sensors, the other half of the package) ----------------------------
    def _init_renderer(self, client):
        try:
            init_renderer(client)
        except Exception as e:  # noqa: BLE001 - fall back to pybullet's default renderer
            rospy.logwarn("lab_sim: renderer plugin not loaded: %s", e)

    def _make_sensors(self):
        noise_cfg = dict(self.world.config.get("noise", {}))
        noise_cfg["enabled"] = self.world.noise_enabled
        try:
            return list(make_sensors(self.world, noise_cfg, np.random.default_rng(self.seed + 1)))
        except Exception as e:  # noqa: BLE001 - a sensor bug must not take the driver down
            rospy.logerr("lab_sim: sensors failed to start: %s", e)
            return []

    # -- callbacks ---------------------------------------------------------------------------
    def _publish_rejected(self, robot, topic, doc_json):
        self.pubs[robot]["rejected"].publish(String(doc_json))

    def _empty_handler(self, robot, name, fn):
        def handler(_req):
            try:
                ok, text = self.bridge.call_empty(robot, name, fn)
            except DriverDead as e:
                raise rospy.ServiceException(str(e))
            if not ok:    # the driver's callback returned false: the call fails
                raise rospy.ServiceException(text)
            return EmptyResponse()
        return handler

    # -- arm_1/arm_controller/follow_joint_trajectory (upstream: an actionlib ActionServer) ----
    def _trajectory_servers(self):
        """One control_msgs/FollowJointTrajectory action server per arm, with upstream's goal and
        cancel callbacks (lab_sim.trajectory: the rules; lab_sim.bridge: the arm's controllers);
        success is checked with the joint states, as upstream does."""
        self.active_goal = {r: None for r in ROBOTS}
        self.traj_servers = {}
        for r in ROBOTS:
            srv = actionlib.ActionServer("/%s/arm_1/arm_controller/follow_joint_trajectory" % r,
                                         FollowJointTrajectoryAction,
                                         goal_cb=lambda gh, rr=r: self._trajectory_goal(rr, gh),
                                         cancel_cb=lambda gh, rr=r: self._trajectory_cancel(rr, gh),
                                         auto_start=False)
            srv.start()
            self.traj_servers[r] = srv

    def _trajectory_goal(self, robot, gh):
        if self.bridge.dead[robot]:
            return                         # a dead driver answers nothing: the goal stays pending
        rospy.loginfo("Goal for arm of /%s received", robot)
        goal = gh.get_goal()
        ok, detail = self.bridge.follow_trajectory(robot, goal.trajectory.joint_names, goal.trajectory.points)
        if not ok:
            gh.set_rejected(text=str(detail))
            return
        gh.set_accepted()
        self.active_goal[robot] = gh      # replaces the active goal without ending it, as upstream

    def _trajectory_cancel(self, robot, gh):
        self.bridge.cancel_trajectory(robot)
        if self.active_goal[robot] is not None and self.active_goal[robot] == gh:
            gh.set_canceled()
            self.active_goal[robot] = None

    def _check_trajectories(self):
        for r in ROBOTS:
            gh = self.active_goal[r]
            if gh is not None and self.bridge.trajectory_done(r):
                self.active_goal[r] = None
                gh.set_succeeded(FollowJointTrajectoryResult(error_code=FollowJointTrajectoryResult.SUCCESSFUL),
                                 "trajectory successful")

    # -- publishing --------------------------------------------------------------------------
    def _stamp(self):
        return rospy.Time.from_sec(self.world.sim_time)

    @staticmethod
    def _tf_msg(parent, child, t, stamp):
        m = TransformStamped()
        m.header.stamp, m.header.frame_id, m.child_frame_id = stamp, parent, child
        m.transform.translation.x, m.transform.translation.y, m.transform.translation.z = np.asarray(t)[:3, 3]
        (m.transform.rotation.x, m.transform.rotation.y, m.transform.rotation.z,
         m.transform.rotation.w) = matrix_to_quat(t)
        return m

    def _publish_static_tf(self):
        stamp = self._stamp()
        self.static_tf.sendTransform([
            self._tf_msg(self.map_frame, self.hawk_frame, self.world.camera_pose("hawk"), stamp),
            self._tf_msg(self.map_frame, "dummy/arm_link_0", self.world.dummy_base_pose(), stamp)])

    def _pose_msg(self, pos, q, stamp):
        m = PoseStamped()
        m.header.stamp, m.header.frame_id = stamp, self.map_frame
        m.pose.position.x, m.pose.position.y, m.pose.position.z = pos
        m.pose.orientation.x, m.pose.orientation.y, m.pose.orientation.z, m.pose.orientation.w = q
        return m

    def _publish_states(self):
        stamp = self._stamp()
        b = self.bridge
        self._check_trajectories()
        for r in ROBOTS:
            state = b.joint_states(r)
            if state is None:
                continue
            js = JointState()
            js.header.stamp = stamp
            js.name, js.position, js.velocity, js.effort = state
            for pub in self.pubs[r]["js"]:
                pub.publish(js)
        self._publish_ground_truth(stamp)
        odom = b.odometry()
        if odom is None:
            return
        # Rose's odometry (commanded velocity x time) and its tf
        (x, y, yaw), (vx, vy, wz) = odom
        od = Odometry()
        od.header.stamp, od.header.frame_id, od.child_frame_id = stamp, self.odom_frame, self.base_frame
        od.pose.pose.position.x, od.pose.pose.position.y = x, y
        _, _, od.pose.pose.orientation.z, od.pose.pose.orientation.w = _yaw_quat(yaw)
        od.twist.twist.linear.x, od.twist.twist.linear.y, od.twist.twist.angular.z = vx, vy, wz
        self.pubs["rose"]["odom"].publish(od)
        t = np.eye(4)
        t[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
        t[:2, 3] = (x, y)
        self.tf_pub.publish(TFMessage([self._tf_msg(self.odom_frame, self.base_frame, t, stamp)]))
        bj = JointState()
        bj.header.stamp = stamp
        bj.name, bj.position, bj.velocity = b.wheel_states()
        self.pubs["rose"]["base_js"].publish(bj)

    def _publish_ground_truth(self, stamp):
        """Poses in map for tests and reports only (no RATS node reads them)."""
        w = self.world
        rx, ry, ryaw = w.rose_pose()
        self.pubs["rose"]["gt"].publish(self._pose_msg((rx, ry, 0.0), _yaw_quat(ryaw), stamp))
        t = w.dummy_base_pose()
        self.pubs["dummy"]["gt"].publish(self._pose_msg(np.asarray(t)[:3, 3], matrix_to_quat(t), stamp))
        pos, q = w.object_pose()
        self.gt_object.publish(self._pose_msg(pos, q, stamp))

    def _publish_events(self, events):
        for robot, text in events:
            rospy.logwarn("/%s: %s", robot, text)
            pub = self.pubs[robot].get("contact")
            if pub is not None:
                pub.publish(String(text))

    # -- main loop ---------------------------------------------------------------------------
    def spin(self):
        w = self.world
        self.own_clock = self._stop_clock_subscription()
        self.next_clock = self.next_js = w.sim_time
        self.wall0, self.sim0 = time.monotonic(), w.sim_time
        try:
            while not rospy.is_shutdown():
                try:
                    self._step_once()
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
            rospy.logdebug("lab_sim: keeping the /clock subscription (%s)", e)
            return False

    def _step_once(self):
        """One physics step: queued commands, physics, the publications that are due, pacing."""
        events = self.bridge.step()
        if events:
            self._publish_events(events)
        t = self.world.sim_time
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
    rospy.init_node("lab_sim")
    forward_logging_to_rosconsole()
    try:
        node = RosBridge()
    except Exception as e:  # noqa: BLE001 - say why the simulator cannot start, then exit
        rospy.logfatal("lab_sim: cannot start: %s", e)
        raise
    node.spin()
