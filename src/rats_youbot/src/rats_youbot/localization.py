"""Rose's localization in the map (no ROS; inputs injected): odometry + the laser's wall lines.

Two estimators with one interface (``on_odom``, ``on_scan``, ``after_move``, ``pose``,
``covariance``, ``map_to_odom``, ``source``), selected by ``~localizer``:

* :class:`FusedLocalizer` (``fused``, default) — an extended Kalman filter whose state is the
  correction ``map → odom`` (x, y, yaw). Odometry increments grow its covariance (they are
  trusted little along base y, where the mecanum rollers slip: SPEC §9); every laser scan
  updates it with the wall faces of the map it sees. The scan is matched at its own stamp (the
  odometry is kept for ``history`` s), so a moving base is localized without latency error.
* :class:`ThesisLocalizer` (``thesis``, thesis 6.5) — after a move the target becomes the new
  pose, then one laser correction: RANSAC lines of the whole scan, assigned to the east or the
  north wall by their normal and the known yaw; among a wall's candidate lines (the wall or the
  window row) odometry's rough position *chooses* the nearest, and that line's laser value l is
  the new axis value — there is no gate that drops the laser (run 9, 7.3: the one case where the
  choice fell on the window row).

Wall measurement (:func:`extract_walls`): the scan is put into the map with the current
estimate; a laser point belongs to a wall piece of :class:`rats_youbot.base_map.LabMap` when it
lies along that piece (``end_margin`` inside its ends: the recess edges and their mixed pixels
stay out), within ``gate`` of it and not at a grazing angle (``max_incidence_deg``). Which piece
a point belongs to is decided by its position *along* the wall, which the perpendicular walls
fix well, not by its distance from the wall — so a recess 15 cm behind the face is never taken
for the face, whatever the error across the wall (the thesis' run 9). Per piece,
``rats_perception.nearest_parallel_line`` (the orientation known) takes the nearest dense band,
``rats_perception.fit_lines_2d`` refits its line: distance and direction are one measurement.

Poses are (x, y, yaw) of ``base_footprint``; the laser's pose on the base is ``laser_offset``.
"""
import collections
import math
import threading

import numpy as np

from ros_helpers import params

# config/rose.yaml localization: (~localization/<key>), units; youbot.launch loads config/rose_calibration.yaml
# over these (rats_lab calibrate_rose: the laser's measured noise, the start pose's σ)
LOCALIZATION_DEFAULTS = params.declared("rats_youbot", "rose", namespace="localization/")


def wrap(a):
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def compose(a, b):
    """a ⊕ b of planar poses (x, y, yaw)."""
    c, s = math.cos(a[2]), math.sin(a[2])
    return (a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], wrap(a[2] + b[2]))


def inverse(a):
    c, s = math.cos(a[2]), math.sin(a[2])
    return (-c * a[0] - s * a[1], s * a[0] - c * a[1], wrap(-a[2]))


def between(a, b):
    """a⁻¹ ⊕ b: pose b seen from pose a."""
    return compose(inverse(a), b)


def scan_points(ranges, angle_min, angle_increment, range_min=0.0, range_max=float("inf")):
    """(N, 2) laser-frame points of the valid ranges of a LaserScan."""
    r = np.asarray(ranges, float)
    a = angle_min + angle_increment * np.arange(len(r))
    ok = np.isfinite(r) & (r > range_min) & (r < range_max)
    return np.stack([r[ok] * np.cos(a[ok]), r[ok] * np.sin(a[ok])], axis=1)


WallObservation = collections.namedtuple("WallObservation", "piece distance angle sigma_d sigma_a num_points range")


def extract_walls(points, laser_pose, lab_map, cfg=None, gate=None):
    """Wall pieces seen in a scan: [WallObservation] with ``distance``/``angle`` the piece's line
    in the laser frame (Hesse form, normal from the laser towards the wall) and their σ.
    ``points``: (N, 2) laser frame; ``laser_pose``: (x, y, yaw) of the laser in the map (the
    estimate)."""
    import rats_perception
    c = dict(LOCALIZATION_DEFAULTS, **(cfg or {}))
    gate = c["gate"] if gate is None else float(gate)
    pts = np.asarray(points, float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        return []
    lx, ly, lyaw = laser_pose
    R = np.array([[math.cos(lyaw), -math.sin(lyaw)], [math.sin(lyaw), math.cos(lyaw)]])
    L = np.array([lx, ly])
    pm = pts @ R.T + L
    rng = np.linalg.norm(pts, axis=1)
    rays = (pm - L) / np.maximum(rng, 1e-9)[:, None]
    cos_inc = math.cos(math.radians(c["max_incidence_deg"]))
    thr, nmin = float(c["line_threshold"]), int(c["min_inliers"])
    out = []
    for piece in lab_map.pieces:
        n = piece.normal
        length = float(np.linalg.norm(piece.b - piece.a))
        u = (piece.b - piece.a) / length
        along = (pm - piece.a) @ u
        across = pm @ n - piece.offset
        sel = ((along > c["end_margin"]) & (along < length - c["end_margin"]) & (np.abs(across) < gate)
               & (rays @ n >= cos_inc))
        if np.count_nonzero(sel) < nmin:
            continue
        alpha = wrap(math.atan2(n[1], n[0]) - lyaw)
        p, r = pts[sel], rng[sel]
        # the band's half-width follows the range noise (3 σ): a fixed band narrower than the
        # noise at 3 m would cut the distribution one-sidedly and bias the wall nearer
        half = np.maximum(thr, 3.0 * c["range_sigma_rel"] * r)
        line = rats_perception.nearest_parallel_line(p, alpha, threshold=float(np.median(half)), min_inliers=nmin)
        if line is None:
            continue
        dist, ang, angle_known = float(line["distance"]), alpha, False
        band = _band(p, r, half, ang, dist, c)
        if band is None:
            continue
        try:
            fits = rats_perception.fit_lines_2d(p[band], threshold=float(np.median(half[band])), max_lines=1,
                                                min_inliers=nmin)
        except ValueError:
            fits = []
        if fits and abs(wrap(fits[0]["angle"] - alpha)) < math.radians(10.0):
            ang, angle_known = float(fits[0]["angle"]), True
            band = _band(p, r, half, ang, float(fits[0]["distance"]), c)
            if band is None:
                continue
        q, rb = p[band], r[band]
        w = 1.0 / rb ** 2                       # inverse range variance
        nl = np.array([math.cos(ang), math.sin(ang)])
        dist = float(np.sum(w * (q @ nl)) / np.sum(w))
        r_mean = float(np.sqrt(len(rb) / np.sum(w)))   # the range the weighted mean behaves like
        k = len(rb)
        sig_pt = c["range_sigma_rel"] * r_mean
        sigma_d = math.sqrt(sig_pt ** 2 / k + (c["bias_sigma_rel"] * r_mean) ** 2 + c["sigma_floor"] ** 2)
        t = q @ np.array([-math.sin(ang), math.cos(ang)])
        span = max(float(t.max() - t.min()), 0.05)
        sigma_a = math.sqrt(12.0 * sig_pt ** 2 / (k * span ** 2) + math.radians(c["angle_sigma_floor_deg"]) ** 2)
        out.append(WallObservation(piece.name, dist, ang if angle_known else None, sigma_d, sigma_a, k, r_mean))
    return out


def _band(p, r, half, angle, dist, cfg, iterations=4):
    """Mask of the points within their 3 σ band around the line (angle, dist), re-centred on the
    band's inverse-variance mean a few times; None when fewer than min_inliers remain."""
    nl = np.array([math.cos(angle), math.sin(angle)])
    d = p @ nl
    w = 1.0 / np.maximum(r, 1e-3) ** 2
    band = None
    for _ in range(iterations):
        band = np.abs(d - dist) <= half
        if np.count_nonzero(band) < int(cfg["min_inliers"]):
            return None
        dist = float(np.sum(w[band] * d[band]) / np.sum(w[band]))
    return band


def predict_wall(piece, laser_pose):
    """(distance, angle) of a wall piece's line in the laser frame at ``laser_pose``."""
    n = piece.normal
    d = piece.offset - n @ np.array(laser_pose[:2])
    return float(d), wrap(math.atan2(n[1], n[0]) - laser_pose[2])


class _OdomHistory:
    """Stamped odometry poses for matching scans at their stamps."""

    def __init__(self, keep):
        self.keep = float(keep)
        self.items = collections.deque()

    def add(self, t, pose):
        if self.items and t < self.items[-1][0]:
            self.items.clear()          # time went backwards (sim restart)
        self.items.append((t, pose))
        while self.items and self.items[0][0] < t - self.keep:
            self.items.popleft()

    def clear(self):
        self.items.clear()

    def at(self, t):
        """Odometry pose at time t (interpolated; the newest one if t is newer); None if older
        than the history."""
        if not self.items:
            return None
        if t >= self.items[-1][0]:
            return self.items[-1][1]
        if t < self.items[0][0]:
            return None
        for (t0, p0), (t1, p1) in zip(self.items, list(self.items)[1:]):
            if t0 <= t <= t1:
                f = 0.0 if t1 <= t0 else (t - t0) / (t1 - t0)
                return (p0[0] + f * (p1[0] - p0[0]), p0[1] + f * (p1[1] - p0[1]),
                        wrap(p0[2] + f * wrap(p1[2] - p0[2])))
        return self.items[-1][1]


class _Base:
    """What both estimators share: the newest odometry and the ``map → odom`` correction."""

    source = ""

    def __init__(self, lab_map, laser_offset=(0.28, 0.0, 0.0), initial_pose=None, config=None):
        self.map = lab_map
        self.cfg = dict(LOCALIZATION_DEFAULTS, **(config or {}))
        self.laser_offset = tuple(float(v) for v in laser_offset)
        self.initial_pose = tuple(float(v) for v in (initial_pose if initial_pose is not None else lab_map.start))
        self.lock = threading.RLock()
        self.odom = None            # newest odometry pose (odom frame)
        self.odom_twist = (0.0, 0.0, 0.0)
        self.odom_stamp = None
        self.offset = self.initial_pose   # map → odom (the odom origin is the start pose)
        self.scans = 0              # scans received
        self.updates = 0            # scans that corrected the estimate
        self.resets = 0

    def _odom_reset(self, pose):
        """Odometry jumped back to its origin (driver restart, lab reset): start over."""
        return (self.odom is not None and math.hypot(pose[0], pose[1]) < 0.01
                and math.hypot(pose[0] - self.odom[0], pose[1] - self.odom[1]) > self.cfg["odom_reset_jump"])

    def pose(self):
        """Estimated (x, y, yaw) of the base in the map now."""
        with self.lock:
            return compose(self.offset, self.odom if self.odom is not None else (0.0, 0.0, 0.0))

    def map_to_odom(self):
        with self.lock:
            return self.offset

    def odom_pose_in_map(self, odom_pose):
        """Where odometry alone puts the base, given the current correction."""
        with self.lock:
            return compose(self.offset, odom_pose)

    def after_move(self, target):
        """Called once the base has stopped after a move towards ``target`` (x, y)."""


class FusedLocalizer(_Base):
    """EKF on the map → odom correction; see the module doc."""

    source = "fused"

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.history = _OdomHistory(self.cfg["history"])
        self.P = self._p0()
        self.rejected_in_row = 0
        self.last_observations = []

    def _p0(self):
        s, sy = self.cfg["init_sigma_xy"], math.radians(self.cfg["init_sigma_yaw_deg"])
        return np.diag([s * s, s * s, sy * sy])

    def _jac(self, odom_pose):
        """∂(offset ⊕ odom)/∂offset."""
        th = self.offset[2]
        ox, oy = odom_pose[0], odom_pose[1]
        return np.array([[1.0, 0.0, -math.sin(th) * ox - math.cos(th) * oy],
                         [0.0, 1.0, math.cos(th) * ox - math.sin(th) * oy],
                         [0.0, 0.0, 1.0]])

    def covariance(self):
        """3×3 covariance of the pose estimate (x, y, yaw) in the map."""
        with self.lock:
            o = self.odom if self.odom is not None else (0.0, 0.0, 0.0)
            J = self._jac(o)
            return J @ self.P @ J.T

    def on_odom(self, t, pose, twist=(0.0, 0.0, 0.0)):
        pose = tuple(float(v) for v in pose)
        with self.lock:
            if self._odom_reset(pose):
                self.offset, self.P = self.initial_pose, self._p0()
                self.history.clear()
                self.resets += 1
            elif self.odom is not None:
                d = between(self.odom, pose)
                c = self.cfg
                dist = math.hypot(d[0], d[1])
                corr = c["odom_correlation"]
                sx = c["odom_sigma_x"] * math.sqrt(abs(d[0]) * corr) + 1e-5
                sy = c["odom_sigma_y"] * math.sqrt(abs(d[1]) * corr) + 1e-5
                syaw = (math.radians(c["odom_sigma_yaw_per_m_deg"]) * math.sqrt(dist * corr)
                        + c["odom_sigma_yaw_rel"] * abs(d[2]) + 1e-6)
                yaw = compose(self.offset, self.odom)[2]
                R = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
                Q = R @ np.diag([sx * sx, sy * sy, syaw * syaw]) @ R.T     # pose error, map frame
                Ji = np.linalg.inv(self._jac(pose))
                self.P = self.P + Ji @ Q @ Ji.T
            self.odom, self.odom_twist, self.odom_stamp = pose, tuple(float(v) for v in twist), float(t)
            self.history.add(float(t), pose)

    def on_scan(self, t, points):
        """Correct the estimate with one scan (laser-frame points) taken at time t. Returns the
        number of wall pieces used."""
        with self.lock:
            self.scans += 1
            o = self.history.at(float(t))
            if o is None:
                return 0
            base = compose(self.offset, o)
            laser = compose(base, self.laser_offset)
            J = self._jac(o)
            Pp = J @ self.P @ J.T
            gate = self.cfg["gate"] + 3.0 * math.sqrt(max(Pp[0, 0], Pp[1, 1]))
            obs = extract_walls(points, laser, self.map, self.cfg, gate=gate)
            pieces = {p.name: p for p in self.map.pieces}
            used = self._update_scan([(pieces[ob.piece], ob) for ob in obs], o)
            self.last_observations = obs
            if used:
                self.updates += 1
                self.rejected_in_row = 0
            elif obs:
                self.rejected_in_row += 1
                if self.rejected_in_row >= self.cfg["reinflate_after"]:
                    self.P = self.P * 4.0
                    self.rejected_in_row = 0
            return used

    def _h(self, offset, piece, odom_pose):
        laser = compose(compose(offset, odom_pose), self.laser_offset)
        return predict_wall(piece, laser)

    def _measure(self, piece, ob, odom_pose):
        """(z, h(offset), H, R, distance mask) of one wall observation."""
        with_angle = ob.angle is not None
        z = np.array([ob.distance, ob.angle]) if with_angle else np.array([ob.distance])
        R = np.diag([ob.sigma_d ** 2, ob.sigma_a ** 2]) if with_angle else np.array([[ob.sigma_d ** 2]])

        def h(off):
            d, a = self._h(off, piece, odom_pose)
            return np.array([d, a]) if with_angle else np.array([d])

        h0 = h(self.offset)
        H = np.zeros((len(z), 3))
        eps = 1e-6
        for i in range(3):
            off = list(self.offset)
            off[i] += eps
            hi = h(tuple(off))
            H[:, i] = (hi - h0) / eps
            if with_angle:
                H[1, i] = wrap(hi[1] - h0[1]) / eps
        return z, h0, H, R, np.array([True, False][:len(z)])

    def _update_scan(self, observations, odom_pose):
        """One EKF update with every wall piece of a scan. The laser's per-scan range bias
        (``scan_bias_sigma``) is common to all distances of the scan: it enters R as a
        correlated block, so walls on opposite sides cancel it and several pieces of one wall
        are not taken for independent evidence. Observations further than the Mahalanobis gate
        (each alone) are outliers. Returns the number of pieces used."""
        sb2 = self.cfg["scan_bias_sigma"] ** 2
        kept = []
        for piece, ob in observations:
            z, h0, H, R, dmask = self._measure(piece, ob, odom_pose)
            nu = z - h0
            nu[~dmask] = [wrap(v) for v in nu[~dmask]]
            Rb = R + sb2 * np.outer(dmask, dmask)
            S = H @ self.P @ H.T + Rb
            if float(nu @ np.linalg.solve(S, nu)) <= self.cfg["mahalanobis_gate"]:
                kept.append((nu, H, R, dmask))
        if not kept:
            return 0
        nu = np.concatenate([k[0] for k in kept])
        H = np.vstack([k[1] for k in kept])
        dmask = np.concatenate([k[3] for k in kept]).astype(float)
        R = np.zeros((len(nu), len(nu)))
        i = 0
        for k in kept:
            n = len(k[0])
            R[i:i + n, i:i + n] = k[2]
            i += n
        R += sb2 * np.outer(dmask, dmask)
        S = H @ self.P @ H.T + R
        K = np.linalg.solve(S, H @ self.P).T          # P Hᵀ S⁻¹ (S, P symmetric)
        dx = K @ nu
        self.offset = (self.offset[0] + dx[0], self.offset[1] + dx[1], wrap(self.offset[2] + dx[2]))
        IKH = np.eye(3) - K @ H
        self.P = IKH @ self.P @ IKH.T + K @ R @ K.T
        return len(kept)


class ThesisLocalizer(_Base):
    """The thesis' method (6.5): the target becomes the pose, then one laser correction per axis
    from the wall line that odometry chooses among the candidates."""

    source = "thesis"

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.fact = self.initial_pose        # the pose taken as fact at fact_odom
        self.fact_odom = (0.0, 0.0, 0.0)
        self.last_scan = None                # (t, points)
        self.last_correction = {}

    def covariance(self):
        # the thesis states no uncertainty; 5 cm is what it says odometry is off by (6.5:
        # "da die Position aus der Odometrie um fünf Zentimeter abweicht") - reported only
        s, sy = 0.05, math.radians(self.cfg["init_sigma_yaw_deg"])
        return np.diag([s * s, s * s, sy * sy])

    def pose(self):
        with self.lock:
            o = self.odom if self.odom is not None else self.fact_odom
            return compose(self.fact, between(self.fact_odom, o))

    def map_to_odom(self):
        with self.lock:
            return compose(self.fact, inverse(self.fact_odom))

    def odom_pose_in_map(self, odom_pose):
        with self.lock:
            return compose(self.map_to_odom(), odom_pose)

    def on_odom(self, t, pose, twist=(0.0, 0.0, 0.0)):
        pose = tuple(float(v) for v in pose)
        with self.lock:
            if self._odom_reset(pose):
                self.fact, self.fact_odom = self.initial_pose, (0.0, 0.0, 0.0)
                self.resets += 1
            self.odom, self.odom_twist, self.odom_stamp = pose, tuple(float(v) for v in twist), float(t)

    def on_scan(self, t, points):
        with self.lock:
            self.scans += 1
            self.last_scan = (float(t), np.asarray(points, float))
            return 0

    def after_move(self, target):
        """Thesis 6.5, in its order: "Zunächst wird die Zielposition als neue Position angenommen.
        Diese wird anschließend durch die Sensordaten aus der Lasermessung aktualisiert." The
        scan's RANSAC lines are assigned to a wall by their normal and the known z rotation ("Der
        Normalenvektor wird dazu genutzt, die Gerade der entsprechenden Wand zuzuweisen. Dafür wird
        die bekannte Z-Rotation der Plattform genutzt"); the distance to the east wall gives x, to
        the north wall y. Between the wall and the window row "wird ein Abgleich mit der groben
        Position, die durch die Odometrie erfasst wird, durchgeführt": odometry chooses the
        candidate line nearest to it, and that line's value is used - whatever its distance from
        odometry (the thesis: the comparison cannot even tell the wall from the window row, since
        odometry is off by 5 cm; 7.3 run 9 is the one case it chose wrong). ``last_correction``
        keeps o (odometry), the target and l (laser) per axis: the thesis' η = o - l (7.3)."""
        import rats_perception
        with self.lock:
            odo = self.pose()                              # odometry's rough position o
            new = [float(target[0]), float(target[1]), odo[2]]
            self.last_correction = {"odometry": odo, "target": tuple(new[:2]), "laser": {}, "candidates": {}}
            if self.last_scan is not None and len(self.last_scan[1]) >= self.cfg["min_inliers"]:
                try:
                    lines = rats_perception.fit_lines_2d(self.last_scan[1], threshold=self.cfg["line_threshold"],
                                                         max_lines=6, min_inliers=self.cfg["min_inliers"])
                except ValueError:
                    lines = []
                laser = compose(odo, self.laser_offset)
                lever = compose((0.0, 0.0, odo[2]), self.laser_offset)   # the laser's offset from the base in map
                for axis, name in ((0, "east"), (1, "north_0")):
                    piece = next((p for p in self.map.pieces if p.name == name), None)
                    if piece is None:
                        continue
                    _, a_pred = predict_wall(piece, laser)
                    # the wall's lines: normal within 10 deg of where the known yaw puts it
                    cand = [l for l in lines if abs(wrap(l["angle"] - a_pred)) < math.radians(10.0)]
                    if not cand:
                        continue
                    # one line per physical face: sequential RANSAC with a band narrower than the range
                    # noise splits a far wall into parallel fragments a few cm apart; within 3 σ of the
                    # range noise the fragments are one face and the best supported stands for it (the
                    # wall and the window row, 15 cm apart, stay two candidates)
                    cand.sort(key=lambda l: -l["num_inliers"])
                    faces = []
                    for l in cand:
                        near = 3.0 * self.cfg["range_sigma_rel"] * abs(l["distance"])
                        if all(abs(l["distance"] - f["distance"]) > near for f in faces):
                            faces.append(l)
                    # laser position across the wall from each line's distance: offset - n·L = d
                    values = [(piece.offset - l["distance"]) / piece.normal[axis] - lever[axis] for l in faces]
                    self.last_correction["candidates"][axis] = [float(v) for v in values]
                    l_axis = min(values, key=lambda v: abs(v - odo[axis]))   # odometry chooses the line
                    self.last_correction["laser"][axis] = float(l_axis)
                    new[axis] = float(l_axis)                      # ... and the laser value is used
            self.fact = (new[0], new[1], new[2])
            self.fact_odom = self.odom if self.odom is not None else (0.0, 0.0, 0.0)


def make_localizer(kind, lab_map, laser_offset=(0.28, 0.0, 0.0), initial_pose=None, config=None):
    """``fused`` | ``thesis`` → the estimator (ValueError otherwise)."""
    kinds = {"fused": FusedLocalizer, "thesis": ThesisLocalizer}
    if kind not in kinds:
        raise ValueError("~localizer must be one of %s, got %r" % (" | ".join(sorted(kinds)), kind))
    return kinds[kind](lab_map, laser_offset, initial_pose, config)
