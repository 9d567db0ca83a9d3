"""A fake mecanum base with odometry and a laser for unit tests (no ROS, no master).

    clock = FakeClock()                               # rats_youbot.testing
    base = FakeBase(clock, lab_map, slip_y=0.3)       # true pose starts at lab_map.start
    loc = FusedLocalizer(lab_map)
    base.attach(loc)                                  # odometry at 50 Hz, scans at 10 Hz
    driver = BaseDriver(base.io(), loc, lab_map)

The true motion deviates from the command like lab_sim's (SPEC §9): ``short_x`` (fraction lost
along base x), ``slip_y`` (fraction gained along base y), ``yaw_per_m`` (rad/m); odometry is the
command × time. Scans are ray-cast against the map's walls (recesses included) with σ =
``laser_sigma`` × range, plus a range bias drawn per scan with σ = ``scan_bias`` (m). Faults: ``silent`` (no more odometry), ``blocked`` (nothing moves),
``odom_offset`` (added to the odometry pose, e.g. a 5 cm error).
"""
import math

import numpy as np

from rats_youbot import localization as L
from rats_youbot.localization import compose
from rats_youbot.rose import RoseMember, base_matrix
from rats_youbot.testing import FakeArm, FakeClock


def map_segments(lab_map):
    """Wall segments of a LabMap for rats_perception.synthetic.scan_2d (recess sides included)."""
    W, H = lab_map.size
    segs, x = [], 0.0
    for x0, x1, depth in lab_map.recesses:
        segs += [((x, 0.0), (x0, 0.0)), ((x0, 0.0), (x0, -depth)), ((x0, -depth), (x1, -depth)), ((x1, -depth), (x1, 0.0))]
        x = x1
    segs += [((x, 0.0), (W, 0.0)), ((0.0, 0.0), (0.0, H)), ((0.0, H), (W, H)), ((W, 0.0), (W, H))]
    for _, rect in lab_map.obstacles:
        segs += [(tuple(rect[i]), tuple(rect[(i + 1) % 4])) for i in range(4)]
    return segs


class FakeBase:
    def __init__(self, clock, lab_map, start=None, short_x=0.05, slip_y=0.25, yaw_per_m=0.01,
                 laser_sigma=0.01, laser_offset=(0.28, 0.0, 0.0), seed=0, scan_bias=0.0):
        self.clock = clock
        self.map = lab_map
        self.true = tuple(start if start is not None else lab_map.start)
        self.odom_pose = (0.0, 0.0, 0.0)
        self.cmd = (0.0, 0.0, 0.0)
        self.commands = []
        self.short_x, self.slip_y, self.yaw_per_m = short_x, slip_y, yaw_per_m
        self.laser_sigma = laser_sigma
        self.scan_bias = float(scan_bias)
        self.laser_offset = laser_offset
        self.segments = map_segments(lab_map)
        self.rng_seed = seed
        self.silent = False
        self.blocked = False
        self.odom_offset = (0.0, 0.0, 0.0)
        self.listeners = []
        self._t_odom = self._t_scan = 0.0
        self._odom = None
        self._scan_no = 0
        clock.hooks.append(self.step)

    def attach(self, localizer):
        self.listeners.append(localizer)
        self._publish_odom()

    # -- driver side ---------------------------------------------------------------------------
    def send(self, vx, vy, wz):
        self.cmd = (float(vx), float(vy), float(wz))
        self.commands.append(self.cmd)

    def step(self, dt):
        n = max(1, int(math.ceil(dt / 0.005)))
        h = dt / n
        for _ in range(n):
            vx, vy, wz = self.cmd
            if not self.blocked:
                true_tw = (vx * (1 - self.short_x), vy * (1 + self.slip_y),
                           wz + self.yaw_per_m * math.hypot(vx, vy))
                self.true = compose(self.true, (true_tw[0] * h, true_tw[1] * h, true_tw[2] * h))
                self.odom_pose = compose(self.odom_pose, (vx * h, vy * h, wz * h))
            self._t_odom += h
            self._t_scan += h
            if self._t_odom >= 0.02:
                self._t_odom = 0.0
                self._publish_odom()
            if self._t_scan >= 0.1:
                self._t_scan = 0.0
                self._publish_scan()

    def odom_reading(self):
        return compose(self.odom_pose, self.odom_offset) if any(self.odom_offset) else self.odom_pose

    def _publish_odom(self):
        if self.silent:
            return
        twist = (0.0, 0.0, 0.0) if self.blocked else self.cmd
        self._odom = (self.odom_reading(), twist, self.clock.wall())
        for loc in self.listeners:
            loc.on_odom(self.clock.now(), self._odom[0], twist)

    def scan(self):
        from rats_perception.synthetic import scan_2d
        self._scan_no += 1
        pts = scan_2d(self.segments, compose(self.true, self.laser_offset), sigma_rel=self.laser_sigma,
                      seed=self.rng_seed * 100003 + self._scan_no)
        pts = pts[np.all(np.isfinite(pts), axis=1)]
        if self.scan_bias:
            b = np.random.default_rng(self.rng_seed * 7919 + self._scan_no).normal(0.0, self.scan_bias)
            pts = pts * (1.0 + b / np.maximum(np.linalg.norm(pts, axis=1), 1e-6))[:, None]
        return pts

    def _publish_scan(self):
        if not self.listeners:
            return
        pts = self.scan()
        for loc in self.listeners:
            loc.on_scan(self.clock.now(), pts)

    def odom(self):
        return None if self.silent or self._odom is None else self._odom

    def io(self):
        return FakeBaseIO(self)


class FakeBaseIO:
    """The base I/O BaseDriver uses (the ROS one is rats_youbot.ros_io.base.RosBaseIO)."""

    def __init__(self, base):
        self.base = base
        self.clock = base.clock

    def send(self, vx, vy, wz):
        self.base.send(vx, vy, wz)

    def odom(self):
        return self.base.odom()


def make_rose(lab_map, arm_in_map=None, **base_kw):
    """(RoseMember on a FakeArm and this FakeBase with the fused localization, the FakeBase) for
    unit tests; it moves without the signal light. ``arm_in_map(x, y, yaw)`` → 4x4: her arm frame
    ``rose/arm_link_0`` in map for a base pose (tf follows the estimate), if given."""
    clock = FakeClock()
    arm = FakeArm(clock)
    base = FakeBase(clock, lab_map, **base_kw)
    loc = L.make_localizer("fused", lab_map)
    base.attach(loc)
    io = arm.io()
    if arm_in_map is not None:
        io.follow("rose/arm_link_0", lambda: arm_in_map(*loc.pose()))
        # the arm's mount on the base, which RoseMember.lookup composes with the estimate
        io.transforms[("rose/base_footprint", "rose/arm_link_0")] = (
            lambda: np.linalg.inv(base_matrix(*loc.pose())) @ arm_in_map(*loc.pose()))
    m = RoseMember("rose", io=io, base_io=base.io(), localizer=loc, lab_map=lab_map, config={"require_light": False},
                   base_frame="rose/base_footprint")
    return m, base
