"""RATS perception (SPEC §7): object detection and 2-D line fitting on a PCL core.

The heavy lifting is C++ (``rats_perception._core``); this module checks inputs, gives clear
``ValueError`` messages, and converts ``sensor_msgs/PointCloud2`` without copying.

* :func:`detect_objects` — floor removal, HSV filter, Euclidean clusters, one box per cluster.
* :func:`pointcloud2_to_array` — a zero-copy numpy view on a PointCloud2's data buffer.
* :func:`match_object` — pick the detection whose size and aspect ratio fit the stored object.
* :func:`fit_lines_2d` — RANSAC lines in Hesse normal form for the laser wall localization.
"""
import math

import numpy as np

from rats_perception import _core

__all__ = ["detect_objects", "pointcloud2_to_array", "match_object", "match_footprint_limit", "fit_lines_2d", "innermost_lines", "nearest_parallel_line",
           "yaw_of", "yaw_mod_pi", "rgb_to_hsv", "pack_rgb"]

# sensor_msgs/PointField datatypes -> numpy
_PF_DTYPES = {1: "i1", 2: "u1", 3: "i2", 4: "u2", 5: "i4", 6: "u4", 7: "f4", 8: "f8"}
# the parameters' defaults, written down once in the C++ core (detection.h, line_fit.h)
_DETECT = _core.detect_defaults()
_LINES = _core.line_fit_defaults()


def _hsv(value, name):
    try:
        v = [float(x) for x in value]
    except (TypeError, ValueError):
        raise ValueError("%s must be three numbers [h, s, v], got %r" % (name, value))
    if len(v) != 3 or not all(math.isfinite(x) for x in v):
        raise ValueError("%s must be three finite numbers [h, s, v], got %r" % (name, value))
    if not 0.0 <= v[0] <= 360.0:
        raise ValueError("%s: hue must lie in [0, 360] degrees, got %g" % (name, v[0]))
    if not (0.0 <= v[1] <= 1.0 and 0.0 <= v[2] <= 1.0):
        raise ValueError("%s: saturation and value must lie in [0, 1], got %g, %g" % (name, v[1], v[2]))
    return v


def _layout(cloud):
    """(array, layout, offsets) for the core, without copying the points."""
    if not isinstance(cloud, np.ndarray):
        raise ValueError("cloud must be a numpy array ((N, 6) float32 or a PointCloud2 view), got %s"
                         % type(cloud).__name__)
    if cloud.dtype.names:
        names = cloud.dtype.names
        missing = [f for f in ("x", "y", "z", "rgb") if f not in names]
        if missing:
            raise ValueError("structured cloud lacks field(s) %s (has %s)" % (", ".join(missing), ", ".join(names)))
        offsets = []
        for f in ("x", "y", "z", "rgb"):
            dt, off = cloud.dtype.fields[f][:2]
            if dt.itemsize != 4 or dt.kind not in "fui":
                raise ValueError("field %r must be 4 bytes (float32 xyz, packed rgb), got %s" % (f, dt))
            if dt.byteorder == ">" or (dt.byteorder == "=" and np.little_endian is False):
                raise ValueError("big-endian clouds are not supported")
            offsets.append(off)
        if cloud.ndim not in (1, 2):
            raise ValueError("structured cloud must be 1-D or 2-D (organized), got %d-D" % cloud.ndim)
        if cloud.size == 0:
            raise ValueError("cloud is empty")
        return cloud, "packed", offsets
    if cloud.ndim != 2 or cloud.shape[1] != 6:
        raise ValueError("cloud must have shape (N, 6) [x y z r g b], got %s" % (cloud.shape,))
    if cloud.dtype != np.float32:
        raise ValueError("cloud must be float32 (zero-copy), got %s; use cloud.astype(np.float32)" % cloud.dtype)
    if cloud.shape[0] == 0:
        raise ValueError("cloud is empty")
    return cloud, "float6", []


def detect_objects(cloud, hsv_min, hsv_max, plane_threshold=_DETECT["plane_threshold"],
                   cluster_tolerance=_DETECT["cluster_tolerance"], min_points=_DETECT["min_points"],
                   max_points=_DETECT["max_points"], top_tolerance=_DETECT["top_tolerance"],
                   plane_sample_points=_DETECT["plane_sample_points"], max_footprint=None, return_info=False):
    """Detect boxes of one colour standing on the floor.

    ``cloud``: (N, 6) float32 ``x y z r g b`` (rgb 0–255) or a structured array with float32
    ``x, y, z`` and packed ``rgb`` (e.g. :func:`pointcloud2_to_array`); NaN points are skipped.
    ``hsv_min``/``hsv_max``: ``[h, s, v]``, h in degrees 0–360, s and v 0–1 (PCL's convention);
    ``h_min > h_max`` wraps through 0°. Distances in metres, in the cloud's frame. The floor is
    the dominant plane, fitted by RANSAC on an even subsample of about ``plane_sample_points``;
    coloured points within ``plane_threshold`` of it are dropped.

    Returns a list of detections, largest first, each a dict: ``center`` (3, the box centre),
    ``rotation`` (3×3, columns = long axis, short axis, floor normal — from PCL's
    MomentOfInertiaEstimation of the top surface, laid into the floor plane), ``extent`` (l, w, h),
    ``num_points``, ``top_center`` (centre of the top face), and PCL's raw oriented box of the
    whole cluster (``obb_center``, ``obb_rotation``, ``obb_extent``). With ``return_info`` the
    result is ``(detections, info)`` with the floor plane and point counts.

    ``max_footprint`` (m, e.g. :func:`match_footprint_limit`): a cluster whose box would certainly
    have a floor diagonal ``hypot(l, w)`` above it is left out before any box is computed (a large
    distractor of the object's colour then costs two projections instead of its moment analysis);
    every other detection is the same as without it. ``info["num_rejected"]`` counts them.
    """
    arr, layout, offsets = _layout(cloud)
    lo, hi = _hsv(hsv_min, "hsv_min"), _hsv(hsv_max, "hsv_max")
    for name, val in (("plane_threshold", plane_threshold), ("cluster_tolerance", cluster_tolerance)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ValueError("%s must be a positive distance in metres, got %r" % (name, val))
    if not (isinstance(top_tolerance, (int, float)) and math.isfinite(top_tolerance) and top_tolerance >= 0):
        raise ValueError("top_tolerance must be >= 0 m, got %r" % (top_tolerance,))
    if int(plane_sample_points) < 100:
        raise ValueError("plane_sample_points must be >= 100, got %r" % (plane_sample_points,))
    if int(min_points) < 1 or int(max_points) < int(min_points):
        raise ValueError("need 1 <= min_points <= max_points, got %r, %r" % (min_points, max_points))
    if max_footprint is not None and not (isinstance(max_footprint, (int, float)) and math.isfinite(max_footprint)
                                          and max_footprint > 0):
        raise ValueError("max_footprint must be a positive length in metres or None, got %r" % (max_footprint,))
    out = _core.detect_objects(arr, layout, offsets, lo, hi, float(plane_threshold),
                               float(cluster_tolerance), int(min_points), int(max_points), float(top_tolerance),
                               _DETECT["plane_max_iterations"], int(plane_sample_points), float(max_footprint or 0.0))
    dets = out.pop("detections")
    return (dets, out) if return_info else dets


def pointcloud2_to_array(msg):
    """A numpy structured view (no copy) on ``msg.data`` of a sensor_msgs/PointCloud2.

    Shape ``(height, width)`` (organized) or ``(width,)`` for ``height == 1``; one field per
    PointField (only ``count == 1`` fields), strides from ``point_step`` and ``row_step``. The
    view is read-only when ``msg.data`` is ``bytes`` (rospy's default).
    """
    if msg.is_bigendian:
        raise ValueError("big-endian PointCloud2 is not supported")
    names, formats, offsets = [], [], []
    for f in msg.fields:
        if f.datatype not in _PF_DTYPES:
            raise ValueError("field %r has unknown datatype %d" % (f.name, f.datatype))
        if f.count != 1:
            continue
        names.append(f.name)
        formats.append("<" + _PF_DTYPES[f.datatype])
        offsets.append(f.offset)
    if msg.point_step <= 0:
        raise ValueError("point_step must be > 0, got %d" % msg.point_step)
    dtype = np.dtype({"names": names, "formats": formats, "offsets": offsets, "itemsize": msg.point_step})
    h, w = int(msg.height), int(msg.width)
    if h * w == 0:
        raise ValueError("cloud is empty (%d x %d)" % (h, w))
    row_step = int(msg.row_step) if msg.row_step else w * msg.point_step
    if row_step < w * msg.point_step:
        raise ValueError("row_step %d < width * point_step %d" % (row_step, w * msg.point_step))
    need = (h - 1) * row_step + w * msg.point_step
    data = msg.data
    if isinstance(data, (list, tuple)):  # a hand-made message; the wire type is bytes
        data = bytes(bytearray(data))
    if len(data) < need:
        raise ValueError("data has %d bytes, %d x %d points need %d" % (len(data), h, w, need))
    arr = np.ndarray(shape=(h, w), dtype=dtype, buffer=data, strides=(row_step, msg.point_step))
    return arr[0] if h == 1 else arr


def _sorted3(v):
    return sorted((abs(float(x)) for x in v), reverse=True)


def _match_bounds(expected_extent, tolerance, abs_tolerance):
    """((l, dl), (w, dw)): the expected floor extents (long first) and the slack match_object allows."""
    try:
        exp = [float(x) for x in expected_extent]
    except (TypeError, ValueError):
        raise ValueError("expected_extent must be [l, w, h] in metres, got %r" % (expected_extent,))
    if len(exp) != 3 or not all(math.isfinite(x) and x > 0 for x in exp):
        raise ValueError("expected_extent must be three positive lengths [l, w, h], got %r" % (expected_extent,))
    if not (isinstance(tolerance, (int, float)) and 0 < tolerance < 1):
        raise ValueError("tolerance must be a relative error in (0, 1), got %r" % (tolerance,))
    if not (isinstance(abs_tolerance, (int, float)) and 0 <= abs_tolerance < 1):
        raise ValueError("abs_tolerance must be a length in [0, 1) m, got %r" % (abs_tolerance,))
    el, ew = sorted(exp[:2], reverse=True)
    return (el, tolerance * el + abs_tolerance), (ew, tolerance * ew + abs_tolerance)


def match_object(detections, expected_extent, tolerance=0.3, abs_tolerance=0.0, min_points=1):
    """The detection whose box fits ``expected_extent`` ([l, w, h] in m) best, or ``None``.

    A detection qualifies if its floor extents (long, short) are each within
    ``tolerance · expected + abs_tolerance`` of the expected ones (relative tolerance 0.3 =
    ±30 %; ``abs_tolerance`` in m absorbs depth noise at range, which widens a small box by about
    two noise sigmas) and its aspect ratio l/w lies within the ratios those bounds allow; among
    those, the smallest relative size error wins (ties: more points). The height is not compared:
    a flat box's height is the least reliable figure at a distance.
    """
    (el, dl), (ew, dw) = _match_bounds(expected_extent, tolerance, abs_tolerance)
    ratio_lo, ratio_hi = max(el - dl, 1e-9) / (ew + dw), (el + dl) / max(ew - dw, 1e-9)
    best, best_key = None, None
    for d in detections:
        if int(d.get("num_points", 0)) < min_points:
            continue
        l, w = sorted((float(d["extent"][0]), float(d["extent"][1])), reverse=True)
        if w <= 0 or abs(l - el) > dl or abs(w - ew) > dw or not ratio_lo <= l / w <= ratio_hi:
            continue
        key = (abs(l - el) / el + abs(w - ew) / ew, -int(d.get("num_points", 0)))
        if best_key is None or key < best_key:
            best, best_key = d, key
    return best


def match_footprint_limit(expected_extent, tolerance=0.3, abs_tolerance=0.0):
    """The largest floor diagonal ``hypot(l, w)`` (m) a detection can have and still pass
    :func:`match_object` with these arguments: ``detect_objects(..., max_footprint=...)`` may skip
    describing anything larger without changing the match."""
    (el, dl), (ew, dw) = _match_bounds(expected_extent, tolerance, abs_tolerance)
    return math.hypot(el + dl, ew + dw)


def fit_lines_2d(points, threshold=_LINES["threshold"], max_lines=_LINES["max_lines"],
                 min_inliers=_LINES["min_inliers"], max_iterations=_LINES["max_iterations"]):
    """RANSAC lines (PCL's line model) in 2-D points, strongest first.

    ``points``: (N, 2) array of x, y in metres (NaN/inf skipped). Lines are extracted one after
    the other (each line's inliers removed), refitted by least squares, and returned sorted by
    inlier count as dicts: ``angle`` (rad, the normal's direction), ``distance`` (m, ≥ 0) with
    ``x cos(angle) + y sin(angle) = distance``; ``num_inliers``, ``start``/``end`` (extreme inliers),
    ``rms`` (m).

    ``threshold`` should cover the range noise (Hokuyo: σ = 1 % of the range). A band that wide
    can hold a slightly tilted line bridging a wall piece and the window recess behind it; each
    line's inliers are therefore split in halves along it, and if the two half-lines are offset by
    more than ``threshold`` the straighter half's line replaces it (then inliers are re-selected).
    """
    pts = np.asarray(points)
    if pts.dtype.kind not in "fiu":
        raise ValueError("points must be numeric, got %s" % pts.dtype)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError("points must have shape (N, 2), got %s" % (pts.shape,))
    if pts.shape[0] == 0:
        raise ValueError("points are empty")
    if not (isinstance(threshold, (int, float)) and math.isfinite(threshold) and threshold > 0):
        raise ValueError("threshold must be a positive distance in metres, got %r" % (threshold,))
    if int(max_lines) < 1:
        raise ValueError("max_lines must be >= 1, got %r" % (max_lines,))
    if int(min_inliers) < 2:
        raise ValueError("min_inliers must be >= 2, got %r" % (min_inliers,))
    return _core.fit_lines_2d(np.ascontiguousarray(pts, dtype=np.float64), float(threshold),
                              int(max_lines), int(min_inliers), int(max_iterations))


def innermost_lines(lines, angle_tol=math.radians(5.0), min_inliers=1):
    """Among parallel lines (normal angles within ``angle_tol``), keep the one nearest the sensor.

    Seen from inside a room, a wall's face is the nearest of its parallel lines; a window recess
    or niche lies behind it, and may still collect more inliers (it can be longer or nearer the
    sensor's dense rays). Lines with fewer than ``min_inliers`` are dropped first (clutter in front
    of a wall). Returns the kept lines, strongest first.
    """
    cand = [l for l in lines if int(l["num_inliers"]) >= min_inliers]
    kept = []
    for l in sorted(cand, key=lambda l: l["distance"]):
        if any(abs((l["angle"] - k["angle"] + math.pi) % (2 * math.pi) - math.pi) <= angle_tol for k in kept):
            continue
        kept.append(l)
    return sorted(kept, key=lambda l: -int(l["num_inliers"]))


def nearest_parallel_line(points, angle, threshold=0.02, min_inliers=10, iterations=3):
    """The nearest line with a KNOWN normal direction ``angle`` (rad), e.g. perpendicular to a
    wall already fitted: the room's walls are perpendicular (SPEC §5: use the known geometry).

    With the orientation fixed, a tilted RANSAC line can no longer bridge a wall's face and the
    window recess behind it: the points' distances ``d = x cos(angle) + y sin(angle)`` form one
    cluster per parallel line, and the nearest cluster with ``min_inliers`` points within
    ``threshold`` is the face. Returns a line dict like :func:`fit_lines_2d` (``angle``,
    ``distance``, ``num_inliers``, ``rms``) or ``None`` when no such cluster exists.
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError("points must have shape (N, 2), got %s" % (pts.shape,))
    if not (math.isfinite(threshold) and threshold > 0) or int(min_inliers) < 2:
        raise ValueError("threshold must be > 0 and min_inliers >= 2")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    d = np.sort(pts @ np.array([math.cos(angle), math.sin(angle)]))
    d = d[d > 0]
    # the first (nearest) window of width 2*threshold that holds min_inliers points ...
    counts = np.searchsorted(d, d + 2 * threshold, side="right") - np.arange(len(d))
    dense = np.nonzero(counts >= int(min_inliers))[0]
    if len(dense) == 0:
        return None
    centre = float(np.mean(d[dense[0]:dense[0] + counts[dense[0]]]))
    # ... then the mean of the points within threshold of it, a few times (converges on the cluster)
    for _ in range(int(iterations)):
        band = d[np.abs(d - centre) <= threshold]
        centre = float(np.mean(band))
    band = d[np.abs(d - centre) <= threshold]
    return {"angle": float(angle), "distance": centre, "num_inliers": int(len(band)),
            "rms": float(np.sqrt(np.mean((band - centre) ** 2)))}


def yaw_of(rotation, frame_rotation=None):
    """Yaw (rad, in (-π/2, π/2]) of a detection's long axis, optionally after rotating it by
    ``frame_rotation`` (3×3) into another frame. A box is symmetric, so yaw is modulo π."""
    axis = np.asarray(rotation, dtype=float)[:, 0]
    if frame_rotation is not None:
        axis = np.asarray(frame_rotation, dtype=float) @ axis
    return yaw_mod_pi(math.atan2(axis[1], axis[0]))


def yaw_mod_pi(yaw):
    """A box's yaw is defined modulo π: map to (-π/2, π/2]."""
    y = math.fmod(yaw, math.pi)
    if y <= -math.pi / 2:
        y += math.pi
    elif y > math.pi / 2:
        y -= math.pi
    return y


def rgb_to_hsv(r, g, b):
    """PCL's conversion: r, g, b 0–255 → (h degrees, s 0–1, v 0–1)."""
    return _core.rgb_to_hsv(float(r), float(g), float(b))


def pack_rgb(r, g, b):
    """r, g, b (0–255 ints or arrays) → the packed float32 the openni2 driver puts in ``rgb``."""
    u = (np.asarray(r, dtype=np.uint32) << 16) | (np.asarray(g, dtype=np.uint32) << 8) | np.asarray(b, dtype=np.uint32)
    return u.astype(np.uint32).view(np.float32)
