"""The ROS side of rats_lab (rospy, tf2): the scenario driver's wiring (the `tidy_up` node and the
smoke test use it) and the RViz light marker (the `lab_markers` node). The logic stays ROS-free in
``rats_lab.scenario`` and ``rats_lab.markers``.
"""
import math
import os
import threading
import time

import numpy as np
import rospkg
import rospy
import yaml
from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped

from rats import RatsError
from rats.ros_io.client import RatsClient
from rats.ros_io.memory_client import CoreMemory
from ros_helpers import params
from ros_helpers.ros_io import load_params

from rats.ros_io.tf import TfLookup
from ros_helpers.transforms import msg_matrix as pose_matrix  # 4x4 of a geometry_msgs/Pose
from ros_helpers.transforms import yaw_of_quat
from rats_perception import calibration, hawk, hawk_correction
from rats_perception import ros_io as perception_ros_io

from rats_lab import scenario
from rats_lab.markers import MARKER_DEFAULTS, light_marker

TIDY_UP_DEFAULTS = params.declared("rats_lab", "tidy_up")               # config/tidy_up.yaml
CALIBRATE_HAWK_DEFAULTS = params.declared("rats_lab", "calibrate_hawk")  # config/calibrate_hawk.yaml
CALIBRATE_ROSE_DEFAULTS = params.declared("rats_lab", "calibrate_rose")  # config/calibrate_rose.yaml


class GroundTruth:
    """Latest /lab_sim/ground_truth/{object,rose} and Rose's estimate /rose/pose, with Rose's true
    and estimated paths — for the report's error columns and its picture only; no RATS node reads
    ground truth."""

    def __init__(self, object_height, ns="/lab_sim/ground_truth/", estimate_topic="/rose/pose", path_period=0.2):
        self._lock = threading.Lock()
        self._poses = {}
        self._have_object = threading.Event()
        self._half_h = 0.5 * float(object_height)
        self._period = float(path_period)
        self._paths = {"rose_true": [], "rose_estimate": [], "object_true": []}
        self._tf = TfLookup()
        self._subs = [rospy.Subscriber(ns + k, PoseStamped, self._cb, callback_args=k, queue_size=1)
                      for k in ("object", "rose")]
        self._subs.append(rospy.Subscriber(estimate_topic, PoseWithCovarianceStamped, self._estimate_cb, queue_size=1))

    def _record(self, key, pose):
        """Append (t sim, x, y) to a path at most every path_period s (sim)."""
        t = rospy.get_time()
        p = self._paths[key]
        if not p or t - p[-1][0] >= self._period or t < p[-1][0]:
            p.append([round(t, 2), round(pose.position.x, 4), round(pose.position.y, 4)])

    def _cb(self, msg, key):
        with self._lock:
            self._poses[key] = msg.pose
            if key == "rose":
                self._record("rose_true", msg.pose)
            else:
                self._record_object(msg.pose)
        if key == "object":
            self._have_object.set()

    def wait_for_object(self, timeout):
        """Block (wall, at most ``timeout`` s) until the object's true pose arrived; True if it did.
        The scenario reads the truth at its start: with a lab that came up quickly the subscription
        had not delivered yet and the report's gamma was missing."""
        return self._have_object.wait(timeout)

    def _record_object(self, pose):
        """(t sim, x, y, z) of the object whenever it moved by more than 5 mm."""
        p = self._paths["object_true"]
        xyz = (pose.position.x, pose.position.y, pose.position.z)
        if not p or math.dist(p[-1][1:], xyz) > 0.005:
            p.append([round(rospy.get_time(), 2)] + [round(v, 4) for v in xyz])

    def _estimate_cb(self, msg):
        with self._lock:
            self._record("rose_estimate", msg.pose.pose)

    def paths(self):
        with self._lock:
            return {k: [list(v) for v in p] for k, p in self._paths.items()}

    def object_xy(self):
        with self._lock:
            p = self._poses.get("object")
        return None if p is None else (p.position.x, p.position.y)

    def object_pose(self):
        """(x, y, z, yaw) of the object's true pose in map."""
        with self._lock:
            p = self._poses.get("object")
        if p is None:
            return None
        return (p.position.x, p.position.y, p.position.z, yaw_of_quat(p.orientation))

    def object_top_in_rose_arm(self, arm_frame="rose/arm_link_0", base_frame="rose/base_footprint"):
        """The object's top-face centre in Rose's arm frame: truth poses + Rose's own tf."""
        with self._lock:
            obj, rose = self._poses.get("object"), self._poses.get("rose")
        if obj is None or rose is None:
            return None
        try:
            base_arm = self._tf.lookup(base_frame, arm_frame, None, 2.0)
        except RatsError:
            return None
        map_arm = pose_matrix(rose) @ base_arm
        top = np.array([obj.position.x, obj.position.y, obj.position.z + self._half_h, 1.0])
        return tuple((np.linalg.inv(map_arm) @ top)[:3])


def lab_config(path=""):
    path = path or os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "lab.yaml")
    with open(path) as f:
        return yaml.safe_load(f)


def run_from_params():
    """Read the tidy_up node's ~params (:data:`TIDY_UP_DEFAULTS`, config/tidy_up.yaml), run the
    scenario, write the report to ``~report_file`` (JSON; "" = none), return it."""
    p = load_params(TIDY_UP_DEFAULTS)
    members = [m for m in p["members"].split(",") if m]
    timeout, variant = p["timeout"], p["variant"] or None
    cfg = lab_config(p["lab_config"])
    truth = GroundTruth(cfg["object"]["size"][2]) if p["report_ground_truth"] else None
    if truth is not None and not truth.wait_for_object(30.0):
        rospy.logwarn("tidy_up: no /lab_sim/ground_truth/object within 30 s; the report's error columns stay empty")
    report = scenario.run(cfg, RatsClient(connect_timeout=30.0), CoreMemory(timeout=10.0),
                          ground_truth=truth and truth.object_xy, members=members, timeout=timeout,
                          log=rospy.loginfo, variant=variant, object_truth=truth and truth.object_pose,
                          paths=truth and truth.paths, sim_time=rospy.get_time)
    if p["report_file"]:
        with open(p["report_file"], "w") as f:
            f.write(scenario.to_json(report))
    return report


def run_light_marker():
    """The `lab_markers` node's body (after init_node): /signal_light/state (std_msgs/String) as a
    coloured sphere on /signal_light/marker (latched); spins until shutdown.

    Its ~params: :data:`rats_lab.markers.MARKER_DEFAULTS` (config/lab_markers.yaml)."""
    from std_msgs.msg import String
    from visualization_msgs.msg import Marker
    try:
        cfg = load_params(MARKER_DEFAULTS)
    except ValueError as e:
        rospy.logerr("lab_markers: %s; using the defaults", e)
        cfg = dict(MARKER_DEFAULTS)
    frame, position, diameter = cfg["light_frame"], cfg["light_position"], cfg["light_diameter"]
    pub = rospy.Publisher("/signal_light/marker", Marker, queue_size=1, latch=True)

    def show(state):
        try:
            fields = light_marker(state, frame, position, diameter)
        except ValueError as e:
            rospy.logerr_throttle(30, "lab_markers: bad parameter: %s" % e)
            return
        if not fields["known"]:
            rospy.logwarn_throttle(30, "lab_markers: unknown light state %r (shown grey)" % state)
        m = Marker()
        m.header.frame_id = fields["frame_id"]
        m.ns, m.id, m.type, m.action = "signal_light", 0, Marker.SPHERE, Marker.ADD
        m.pose.position.x, m.pose.position.y, m.pose.position.z = fields["position"]
        m.pose.orientation.w = 1.0
        m.scale.x, m.scale.y, m.scale.z = fields["scale"]
        m.color.r, m.color.g, m.color.b, m.color.a = fields["rgba"]
        m.text = fields["text"]
        m.frame_locked = True
        pub.publish(m)

    show("")  # grey until the light reports
    rospy.Subscriber("/signal_light/state", String, lambda msg: show(msg.data), queue_size=5)
    rospy.spin()


PLACE_BY_HAND = "/lab_sim/place_object_by_hand"   # a person with the object and the marks


def calibrate_hawk(spots=None, log=print):
    """Hawk's calibration in the lab (needs an initialised rospy node and a running lab): on each
    spot a person puts the object on its mark (the lab's ``/lab_sim/place_object_by_hand``: the
    object lies a few mm off the mark, and the fit knows only the mark), measured by Hawk's own uncorrected pipeline and fitted by
    :func:`rats_perception.calibration.calibrate`. The node's ~params: Hawk's (config/hawk.yaml),
    :data:`CALIBRATE_HAWK_DEFAULTS` (config/calibrate_hawk.yaml) and the spot checks
    (``rats_perception.calibration.CHECKS``); ~lab_config (lab.yaml) gives the object's colour and
    size, else ~color and ~size."""
    from lab_sim.srv import PlaceObject

    p = load_params(CALIBRATE_HAWK_DEFAULTS)
    checks = load_params(calibration.CHECKS)
    cfg = load_params(hawk.DEFAULTS)
    cfg["correction"] = "none"
    member = hawk.Hawk(io=perception_ros_io.RosCameraIO(cfg["cloud_topic"]), config=cfg,
                       correction=hawk_correction.NoCorrection())
    color, size = p["color"], p["size"]
    if p["lab_config"]:
        with open(p["lab_config"]) as f:
            obj = yaml.safe_load(f)["object"]
        color, size = {"hsv_min": obj["hsv_min"], "hsv_max": obj["hsv_max"]}, obj["size"]
    rospy.wait_for_service(PLACE_BY_HAND, timeout=30.0)
    service = rospy.ServiceProxy(PLACE_BY_HAND, PlaceObject)
    settle = p["settle"]

    def place(x, y, yaw):
        r = service(x, y, yaw)
        return r.success, r.message

    def wait():
        """``settle`` s of sim time (at most 10 s + 5 settle of wall time) after the placement."""
        t_place = rospy.Time.now().to_sec()
        deadline = time.monotonic() + 10.0 + settle * 5
        while rospy.Time.now().to_sec() < t_place + settle and time.monotonic() < deadline:
            time.sleep(0.01)
        return rospy.Time.now().to_sec()

    return calibration.calibrate(place, wait, member, color, size, spots, p["n_clouds"], p["output"] or None, log,
                                 **checks)


def default_rose_calibration_file():
    return os.path.join(rospkg.RosPack().get_path("rats_youbot"), "config", "rose_calibration.yaml")


def calibrate_rose(log=print, **overrides):
    """Rose's laser calibration (needs an initialised rospy node and Rose's driver): Rose stands
    still at her start while ``scans`` scans are collected; rats_youbot.laser_calibration estimates
    the laser's relative range noise and per-scan bias, and the file (default
    rats_youbot/config/rose_calibration.yaml) gets them with the stated placement accuracy as the
    start pose's σ. The node's ~params: :data:`CALIBRATE_ROSE_DEFAULTS` (config/calibrate_rose.yaml),
    ``overrides`` over them. A base that moves during the collection fails it (RuntimeError)."""
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan
    from rats_youbot import laser_calibration as LC

    cfg = dict(load_params(CALIBRATE_ROSE_DEFAULTS), **overrides)
    n = int(cfg["scans"])
    scans, moved, lock = [], [], threading.Lock()
    meta = {}

    def on_scan(m):
        with lock:
            if len(scans) < n:
                scans.append(np.asarray(m.ranges, float))
                meta.update(range_min=float(m.range_min), range_max=float(m.range_max), frame=m.header.frame_id)

    def on_odom(m):
        t = m.twist.twist
        if max(abs(t.linear.x), abs(t.linear.y), abs(t.angular.z)) > 1e-4:
            moved.append(True)

    subs = [rospy.Subscriber(cfg["scan_topic"], LaserScan, on_scan, queue_size=50),
            rospy.Subscriber(cfg["odom_topic"], Odometry, on_odom, queue_size=50)]
    deadline = time.monotonic() + float(cfg["wall_timeout"])
    try:
        while time.monotonic() < deadline and not rospy.is_shutdown():
            with lock:
                if len(scans) >= n:
                    break
            time.sleep(0.05)
    finally:
        for s in subs:
            s.unregister()
    if moved:
        raise RuntimeError("the base moved during the calibration: Rose must stand still")
    if len(scans) < n:
        raise RuntimeError("only %d of %d scans on %s within %.0f s" % (len(scans), n, cfg["scan_topic"], cfg["wall_timeout"]))
    if len({len(r) for r in scans}) != 1:
        raise RuntimeError("the scans differ in length")
    noise = LC.estimate_laser_noise(np.array(scans), meta["range_min"], meta["range_max"], cfg["max_jump"])
    info = {"tool": "calibrate_rose", "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
            "how": "Rose still at her start, %d scans on %s (%s)%s" % (n, cfg["scan_topic"], meta["frame"],
                                                                      ("; " + cfg["note"]) if cfg["note"] else "")}
    doc = LC.calibration_doc(noise, cfg["placement_sigma_xy"], cfg["placement_sigma_yaw_deg"], info)
    path = cfg["output"] or default_rose_calibration_file()
    LC.write_calibration(path, doc)
    log("calibrate_rose: range noise %.2f %% of the range, per-scan bias %.1f mm (%d scans, %d steady beams) -> %s"
        % (100 * noise["range_sigma_rel"], 1e3 * noise["scan_bias_sigma"], noise["scans"], noise["beams"], path))
    return doc
