"""The ROS side of lab_sim's sensors: each sensor object publishes at its own sim-time rate, only when subscribed.

``make_sensors(world, noise_cfg, rng)`` builds them from ``world.config`` (lab.yaml); the bridge
calls ``maybe_publish(sim_time)`` on each one every loop iteration.
"""
import time

import numpy as np

from ros_helpers import clouds
from ros_helpers.transforms import quat_to_matrix, rpy_to_matrix

from lab_sim.sensors import camera, laser, noise

HAWK_TOPIC = "/hawk/depth_registered/points"
HAWK_FRAME = "hawk_rgb_optical_frame"
EYE_TOPIC = "/rose/eye/depth_registered/points"
EYE_FRAME = "rose/eye_rgb_optical_frame"
SCAN_TOPIC = "/rose/scan"
SCAN_FRAME = "rose/laser_link"
ROSE = "rose"
EYE_LINK = "eye_rgb_optical_frame"
LASER_LINK = "laser_link"
# Rose's links the laser sees (everything else of Rose is the base around the laser: ignored)
_VISIBLE_LINK_WORDS = ("arm", "gripper", "finger", "eye", "palm")


def _frame(cfg, default):
    return cfg.get("frame_id", cfg.get("frame", default))


def _to_sec(t):
    return t.to_sec() if hasattr(t, "to_sec") else float(t)


def _stamp(t):
    import rospy
    return t if hasattr(t, "to_sec") else rospy.Time.from_sec(float(t))


def pose_from_config(cfg):
    """4x4 pose from a lab.yaml block: ``position``/``xyz`` and ``orientation`` (quaternion
    [x, y, z, w] or {x, y, z, w}) or ``quaternion`` or ``rpy`` ([roll, pitch, yaw], rad)."""
    pos = cfg.get("position", cfg.get("xyz"))
    if isinstance(pos, dict):
        pos = [pos["x"], pos["y"], pos["z"]]
    if pos is None or len(pos) != 3:
        raise ValueError("camera pose needs position: [x, y, z], got %r" % (pos,))
    rot = None
    for key in ("orientation", "quaternion", "quat", "rpy"):
        if key in cfg:
            val = cfg[key]
            if isinstance(val, dict):
                if "w" in val:
                    val = [val["x"], val["y"], val["z"], val["w"]]
                else:
                    val = [val.get("roll", 0.0), val.get("pitch", 0.0), val.get("yaw", 0.0)]
            if len(val) == 4:
                rot = quat_to_matrix(val)
            elif len(val) == 3:
                rot = rpy_to_matrix(val)
            else:
                raise ValueError("camera %s must have 3 (rpy) or 4 (xyzw) numbers, got %r"
                                 % (key, val))
            break
    if rot is None:
        raise ValueError("camera pose needs orientation (quaternion xyzw) or rpy")
    T = np.eye(4)
    T[:3, :3] = rot
    T[:3, 3] = [float(c) for c in pos]
    return T


class _Sensor(object):
    """Rate keeping in sim time + the subscriber gate + an error boundary."""

    def __init__(self, name, topic, rate_hz, publisher, latency_s=0.0):
        self.name = name
        self.topic = topic
        self.period = 1.0 / float(rate_hz)
        self.latency = float(latency_s)     # s (sim): a frame is published this long after capture
        self.pending = []                   # [(publish at, msg)] captured, not yet published
        self.pub = publisher
        self.next_due = None
        self.last_t = None
        self.published = 0          # messages sent
        self.skipped = 0            # due ticks without a subscriber (nothing rendered)
        self.last_compute_s = None  # wall seconds of the last render/scan + conversion
        self.errors = 0

    def due(self, t):
        if self.last_t is not None and t < self.last_t:   # sim reset: time went back
            self.next_due = None
        self.last_t = t
        if self.next_due is None or t >= self.next_due:
            nxt = (self.next_due or t) + self.period
            self.next_due = nxt if nxt > t else t + self.period
            return True
        return False

    def maybe_publish(self, sim_time):
        """Capture one message if due at ``sim_time`` (s or rospy.Time) and someone listens;
        publish it (stamped with the capture time) ``latency`` s later. True if one was sent."""
        t = _to_sec(sim_time)
        if self.last_t is not None and t < self.last_t:
            self.pending = []                                # sim reset: drop old captures
        sent = self._flush(t)
        if not self.due(t):
            return sent
        if self.pub.get_num_connections() == 0:
            self.skipped += 1
            return sent
        try:
            w0 = time.perf_counter()
            msg = self.compute(t, _stamp(sim_time))
            self.last_compute_s = time.perf_counter() - w0
        except Exception as exc:  # noqa: BLE001 - the bridge must keep running
            self.errors += 1
            _logerr("lab_sim %s: no message this cycle: %s" % (self.name, exc))
            return sent
        self.pending.append((t + self.latency, msg))
        return self._flush(t) or sent

    def _flush(self, t):
        sent = False
        while self.pending and self.pending[0][0] <= t + 1e-9:
            self.pub.publish(self.pending.pop(0)[1])
            self.published += 1
            sent = True
        return sent

    def compute(self, t, stamp):  # pragma: no cover - abstract
        raise NotImplementedError


def _logerr(msg):
    try:
        import rospy
        if rospy.core.is_initialized():
            rospy.logerr_throttle(5.0, msg)
            return
    except ImportError:  # pragma: no cover
        pass
    import logging
    logging.getLogger(__name__).error(msg)


class CloudSensor(_Sensor):
    """An XTion-like camera publishing organized XYZRGB PointCloud2 (see lab_sim.sensors.camera)."""

    def __init__(self, name, topic, frame_id, cfg, pose_fn, client, publisher,
                 depth_noise=None, bias=None, rng=None, lab_seed=None):
        self.cfg = camera.camera_config(cfg)
        _Sensor.__init__(self, name, topic, self.cfg["rate_hz"], publisher, self.cfg["latency_s"])
        self.frame_id = frame_id
        self.pose_fn = pose_fn
        self.client = client
        self.depth_noise = depth_noise or noise.depth_config(None)
        self.bias = bias or noise.hawk_bias_config(None)
        self.rng = rng
        # lab_seed(): the lab's current seed (it changes at /lab_sim/reset); the bias field of the
        # day is the fixed one drifted by that seed (noise.hawk_bias_drifted)
        self.lab_seed = lab_seed
        self._drifted = (None, self.bias)

    def bias_now(self, T):
        """The bias config for the lab's current seed (the drift drawn once per seed)."""
        if self.lab_seed is None:
            return self.bias
        seed = self.lab_seed()
        if self._drifted[0] != seed:
            self._drifted = (seed, noise.hawk_bias_drifted(self.bias, seed, T))
        return self._drifted[1]

    def frame_planes(self):
        """(xyz planes (3, H, W), rgb) as they would be published now (noise and bias applied)."""
        T = self.pose_fn()
        planes, rgb = camera.render_planes(self.client, T, self.cfg)
        noise.add_depth_noise_planes(planes, self.rng, self.depth_noise, self.cfg["fx"])
        noise.apply_hawk_bias_planes(planes, T, self.bias_now(T))
        return planes, rgb

    def frame(self):
        """(xyz (H, W, 3), rgb) as they would be published now (noise and bias applied)."""
        planes, rgb = self.frame_planes()
        return camera.planes_to_xyz(planes), rgb

    def compute(self, t, stamp):
        planes, rgb = self.frame_planes()
        return clouds.to_cloud_msg(None, rgb, self.frame_id, stamp, planes=planes)


class ScanSensor(_Sensor):
    """Rose's Hokuyo URG-04LX (see lab_sim.sensors.laser)."""

    def __init__(self, name, topic, frame_id, cfg, pose_fn, client, publisher,
                 laser_noise=None, rng=None, ignore_bodies=()):
        self.cfg = laser.laser_config(cfg)
        _Sensor.__init__(self, name, topic, self.cfg["rate_hz"], publisher)
        self.frame_id = frame_id
        self.pose_fn = pose_fn
        self.client = client
        self.laser_noise = laser_noise or noise.laser_config(None)
        self.rng = rng
        self.ignore_bodies = ignore_bodies

    def ranges(self):
        return laser.scan(self.client, self.pose_fn(), self.cfg, self.rng, self.laser_noise,
                          self.ignore_bodies)

    def compute(self, t, stamp):
        return laser.to_scan_msg(self.ranges(), self.cfg, self.frame_id, stamp)


def _rose_base_links(client, body):
    """(body, link) pairs of Rose that are her base (the laser looks through them)."""
    import pybullet as p
    out = [(body, -1)]
    for j in range(p.getNumJoints(body, physicsClientId=client)):
        name = p.getJointInfo(body, j, physicsClientId=client)[12].decode()
        if not any(w in name for w in _VISIBLE_LINK_WORDS):
            out.append((body, j))
    return tuple(out)


def _ros_publisher(topic, msg_type):
    import rospy
    return rospy.Publisher(topic, msg_type, queue_size=1)


def make_sensors(world, noise_cfg, rng, publisher_factory=None):
    """Sensor objects for the bridge: Hawk cloud, Eye cloud, Rose's scan (those the lab has).

    ``noise_cfg``: lab.yaml's ``noise`` block (None/False or ``enabled: false`` = exact sensors);
    ``rng``: numpy.random.Generator for the random parts; ``publisher_factory(topic, type)``
    defaults to ``rospy.Publisher(topic, type, queue_size=1)`` (call after rospy.init_node).
    A bad noise block raises ValueError; a sensor whose own config is bad is left out with a
    logged error (the others still start).
    """
    from sensor_msgs.msg import LaserScan, PointCloud2
    make_pub = publisher_factory or _ros_publisher
    depth_n, laser_n, bias_n = noise.noise_configs(noise_cfg)
    cfg = world.config or {}
    cams = cfg.get("cameras", {}) or {}
    client = world.client
    camera.setup_renderer(client)      # EGL if the World called camera.init_renderer first
    has_rose = _has_body(world, ROSE)

    def hawk():
        hawk_cfg = cams["hawk"]
        # the same pose the bridge broadcasts as map -> hawk_rgb_optical_frame
        T_hawk = (world.camera_pose("hawk") if hasattr(world, "camera_pose")
                  else pose_from_config(hawk_cfg))
        topic = hawk_cfg.get("topic", HAWK_TOPIC)
        return CloudSensor("hawk", topic, _frame(hawk_cfg, HAWK_FRAME), hawk_cfg,
                           lambda: T_hawk, client, make_pub(topic, PointCloud2),
                           depth_noise=depth_n, bias=bias_n, rng=rng,
                           lab_seed=lambda: getattr(world, "seed", None))

    def eye():
        eye_cfg = cams["eye"]
        link = eye_cfg.get("link", EYE_LINK)
        if hasattr(world, "link"):
            world.link(ROSE, link)          # a missing link fails here, not every frame
        topic = eye_cfg.get("topic", EYE_TOPIC)
        return CloudSensor("eye", topic, _frame(eye_cfg, EYE_FRAME), eye_cfg,
                           lambda: world.link_pose(ROSE, link), client, make_pub(topic, PointCloud2),
                           depth_noise=depth_n, bias=None, rng=rng)

    def scan():
        las_cfg = cfg["laser"] or {}
        link = las_cfg.get("link", LASER_LINK)
        if hasattr(world, "link"):
            world.link(ROSE, link)
        topic = las_cfg.get("topic", SCAN_TOPIC)
        return ScanSensor("laser", topic, _frame(las_cfg, SCAN_FRAME), las_cfg,
                          lambda: world.link_pose(ROSE, link), client, make_pub(topic, LaserScan),
                          laser_noise=laser_n, rng=rng,
                          ignore_bodies=_rose_base_links(client, world.body(ROSE)))

    sensors = []
    for name, wanted, build in (("hawk camera", "hawk" in cams, hawk),
                                ("eye camera", "eye" in cams and has_rose, eye),
                                ("laser", "laser" in cfg and has_rose, scan)):
        if not wanted:
            continue
        try:
            sensors.append(build())
        except Exception as exc:  # noqa: BLE001 - one bad sensor must not stop the others
            _logerr("lab_sim: %s not started: %s" % (name, exc))
    return sensors


def _has_body(world, name):
    try:
        return world.body(name) is not None
    except (KeyError, ValueError):
        return False
