"""Hawk's position-dependent bias correction (SPEC §7, §10): calibration data and the models
fitted from it. ROS-free (numpy, scipy); ``bench/fidelity.py`` and the tests use it directly.

The wall camera's floor positions carry a smooth bias of several cm (the thesis suspected lens
distortion or an RGB/IR registration error). ``calibrate_hawk`` places the object on marked
spots (:data:`rats_perception.calibration.CALIBRATION_SPOTS`) and stores, per spot, the commanded
(marked) position and Hawk's uncorrected measurement (:class:`Calibration`). A model is fitted
from those pairs when the file is loaded, so every model works from the same data:

* ``tps`` (default): a thin-plate spline (scipy ``RBFInterpolator``, linear polynomial part,
  light smoothing) through the measured bias at each spot — a dense calibration with
  interpolation; it follows a non-separable field between the spots.
* ``thesis``: the thesis' model (6.2): where the optical axis meets the floor (the image centre
  C), the offsets of the measurement from C along the image x and y directions (projected onto
  the floor) are multiplied by a correction factor per direction (+x, −x, +y, −y): four factors.
* ``quadratic``: per axis a quadratic polynomial in (x, y) (the previous model).
* ``none``: uncorrected.

Every model: ``correct(xy)`` → corrected (x, y) for measured (x, y), one point or (N, 2).
:func:`fit_correction` builds one from arrays (``bench/fidelity.py`` computes γ for each).
"""
import os

import numpy as np
import yaml

MODELS = ("tps", "thesis", "quadratic", "none")
DEFAULT_MODEL = "tps"
FILE_FORMAT = "rats_hawk_calibration"
FILE_VERSION = 2
TPS_SMOOTHING = 1e-4   # RBFInterpolator smoothing (m² scale): a few mm of measurement noise


def _xy(a, name, n=None):
    try:
        arr = np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("%s must be numbers, got %r" % (name, a))
    arr2 = np.atleast_2d(arr)
    if arr2.ndim != 2 or arr2.shape[1] != 2 or (n is not None and len(arr2) != n):
        raise ValueError("%s must be (x, y) or (N, 2)%s, got shape %s"
                         % (name, "" if n is None else " with N = %d" % n, arr.shape))
    if not np.all(np.isfinite(arr2)):
        raise ValueError("%s must be finite, got %r" % (name, a))
    return arr, arr2


def floor_axes(T_map_cam, floor_z=0.0):
    """The thesis' reference on the floor for camera pose ``T_map_cam`` (4x4, optical frame in
    map): ``center`` = where the optical axis meets the plane z = ``floor_z``, ``axis_x`` /
    ``axis_y`` = the image x (right) and y (down) directions projected onto the floor (unit,
    map xy)."""
    T = np.asarray(T_map_cam, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError("T_map_cam must be a finite 4x4 matrix, got %s" % (T.shape,))
    o, z = T[:3, 3], T[:3, 2]
    if z[2] >= -1e-6:
        raise ValueError("the camera does not look down at the floor (optical z = %s)" % z)
    t = (floor_z - o[2]) / z[2]
    center = (o + t * z)[:2]
    axes = []
    for k in (0, 1):
        a = T[:2, k]
        norm = np.linalg.norm(a)
        if norm < 1e-6:
            raise ValueError("image axis %d is normal to the floor" % k)
        axes.append(a / norm)
    return {"center": center.tolist(), "axis_x": axes[0].tolist(), "axis_y": axes[1].tolist()}


class NoCorrection:
    kind = "none"
    identity = True

    def correct(self, xy):
        return np.array(xy, dtype=float)


class _Fitted:
    identity = False

    def correct(self, xy):
        """Corrected (x, y) for measured (x, y) (one point or an (N, 2) array)."""
        arr, arr2 = _xy(xy, "xy")
        out = self._correct(arr2)
        return out[0] if arr.ndim == 1 else out


class ThesisCorrection(_Fitted):
    """Per-direction linear factors about the image centre on the floor (thesis 6.2):
    with a, b the measured offsets from ``center`` along ``axis_x``, ``axis_y``, the corrected
    position is center + f_a·a·axis_x + f_b·b·axis_y, f = ``factors`` [x+, x−, y+, y−] by sign."""

    kind = "thesis"

    def __init__(self, center, axis_x, axis_y, factors):
        self.center = np.asarray(center, dtype=float)
        self.axis_x = np.asarray(axis_x, dtype=float)
        self.axis_y = np.asarray(axis_y, dtype=float)
        self.factors = [float(f) for f in factors]
        if len(self.factors) != 4:
            raise ValueError("the thesis model has four factors [x+, x-, y+, y-], got %r" % (factors,))

    def _ab(self, xy):
        d = xy - self.center
        return d @ self.axis_x, d @ self.axis_y

    def _correct(self, xy):
        a, b = self._ab(xy)
        f = self.factors
        a = np.where(a >= 0, f[0] * a, f[1] * a)
        b = np.where(b >= 0, f[2] * b, f[3] * b)
        return self.center + a[:, None] * self.axis_x + b[:, None] * self.axis_y

    @classmethod
    def fit(cls, measured, true, axes):
        m, t = np.asarray(measured, float), np.asarray(true, float)
        model = cls(axes["center"], axes["axis_x"], axes["axis_y"], [1.0] * 4)
        (a, b), (at, bt) = model._ab(m), model._ab(t)
        factors = []
        for u, ut in ((a, at), (b, bt)):
            for side in (u >= 0, u < 0):
                uu = u[side]
                # least squares f for ut ≈ f·u on this side; no spot there: 1 (uncorrected)
                factors.append(float(uu @ ut[side] / (uu @ uu)) if uu.size and uu @ uu > 1e-12 else 1.0)
        model.factors = factors
        return model


class QuadraticCorrection(_Fitted):
    """Measured − true = b(measured), each axis a polynomial in u = x − x0, v = y − y0 with terms
    [1, u, v, u², uv, v²] (fewer when there are few spots)."""

    kind = "quadratic"
    TERMS = 6

    def __init__(self, origin=(2.0, 1.5), dx=(), dy=()):
        self.origin = [float(origin[0]), float(origin[1])]
        self.dx = [float(c) for c in dx]
        self.dy = [float(c) for c in dy]

    @staticmethod
    def _features(xy, origin, n_terms):
        u, v = xy[:, 0] - origin[0], xy[:, 1] - origin[1]
        f = np.stack([np.ones_like(u), u, v, u * u, u * v, v * v], axis=1)
        return f[:, :n_terms]

    def bias(self, xy):
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        out = np.zeros_like(xy)
        for k, c in enumerate((self.dx, self.dy)):
            if c:
                out[:, k] = self._features(xy, self.origin, len(c)) @ np.asarray(c)
        return out

    def _correct(self, xy):
        return xy - self.bias(xy)

    @classmethod
    def fit(cls, measured, true, origin=(2.0, 1.5), n_terms=None):
        m, t = np.asarray(measured, float), np.asarray(true, float)
        n = len(m)
        if n_terms is None:
            n_terms = 6 if n >= 10 else (3 if n >= 4 else 1)
        if not 1 <= n_terms <= cls.TERMS or n < n_terms:
            raise ValueError("%d terms need at least as many placements (have %d)" % (n_terms, n))
        f = cls._features(m, origin, n_terms)
        err = m - t
        cx = np.linalg.lstsq(f, err[:, 0], rcond=None)[0]
        cy = np.linalg.lstsq(f, err[:, 1], rcond=None)[0]
        return cls(origin, cx.tolist(), cy.tolist())


class TpsCorrection(_Fitted):
    """A thin-plate spline through the bias (measured − true) at each spot, evaluated at the
    measured position (scipy ``RBFInterpolator``, kernel thin_plate_spline, degree 1)."""

    kind = "tps"

    def __init__(self, measured, true, smoothing=TPS_SMOOTHING):
        from scipy.interpolate import RBFInterpolator
        m, t = np.asarray(measured, float), np.asarray(true, float)
        if len(m) < 3:
            raise ValueError("a thin-plate spline needs at least 3 spots (have %d)" % len(m))
        self.smoothing = float(smoothing)
        self._rbf = RBFInterpolator(m, m - t, kernel="thin_plate_spline", degree=1, smoothing=self.smoothing)

    def _correct(self, xy):
        return xy - self._rbf(xy)


def fit_correction(kind, measured, true, axes=None, **options):
    """A ``kind`` model (:data:`MODELS`) fitted to measured vs true (N, 2) map positions; the
    thesis model also needs ``axes`` (:func:`floor_axes`)."""
    if kind not in MODELS:
        raise ValueError("unknown Hawk correction %r (known: %s)" % (kind, ", ".join(MODELS)))
    if kind == "none":
        return NoCorrection()
    _, m = _xy(measured, "measured positions")
    _, t = _xy(true, "true positions", len(m))
    if len(m) < 1:
        raise ValueError("calibration needs at least one placement")
    if kind == "thesis":
        if axes is None:
            raise ValueError("the thesis correction needs the camera's floor axes (center, axis_x, axis_y)")
        return ThesisCorrection.fit(m, t, axes)
    if kind == "quadratic":
        return QuadraticCorrection.fit(m, t, **options)
    return TpsCorrection(m, t, **options)


def residuals(correction, measured, true):
    """Distances (m) between corrected measurements and the truth, (N,)."""
    return np.linalg.norm(np.atleast_2d(correction.correct(measured)) - np.atleast_2d(np.asarray(true, float)), axis=1)


class Calibration:
    """What ``calibrate_hawk`` measured: per spot the commanded (marked) map position and Hawk's
    uncorrected measurement, plus the camera's floor axes (for the thesis model).

    File (YAML)::

        format: rats_hawk_calibration
        version: 2
        frame: map
        camera: {center: [x, y], axis_x: [ux, uy], axis_y: [vx, vy]}   # floor_axes()
        spots:                                  # m, map
          - {commanded: [x, y], measured: [x, y]}
        info: {...}                             # free-form (tool, date, rms per model)

    Anything else → ``ValueError`` naming the problem.
    """

    def __init__(self, commanded, measured, axes, frame="map", info=None):
        _, self.commanded = _xy(commanded, "commanded positions")
        _, self.measured = _xy(measured, "measured positions", len(self.commanded))
        self.axes = self._check_axes(axes)
        self.frame = str(frame)
        self.info = dict(info or {})

    @staticmethod
    def _check_axes(axes):
        if not isinstance(axes, dict) or set(axes) != {"center", "axis_x", "axis_y"}:
            raise ValueError("camera must be {center, axis_x, axis_y}, got %r" % (axes,))
        out = {}
        for k in ("center", "axis_x", "axis_y"):
            arr, _ = _xy(axes[k], "camera." + k)
            if arr.shape != (2,):
                raise ValueError("camera.%s must be [x, y], got %r" % (k, axes[k]))
            out[k] = arr.tolist()
        return out

    def model(self, kind=DEFAULT_MODEL, **options):
        return fit_correction(kind, self.measured, self.commanded, self.axes, **options)

    def to_dict(self):
        return {"format": FILE_FORMAT, "version": FILE_VERSION, "frame": self.frame, "camera": self.axes,
                "spots": [{"commanded": [round(float(c), 6) for c in c_], "measured": [round(float(m), 6) for m in m_]}
                          for c_, m_ in zip(self.commanded, self.measured)],
                "info": self.info}

    @classmethod
    def from_dict(cls, d):
        if not isinstance(d, dict) or d.get("format") != FILE_FORMAT:
            raise ValueError("not a hawk calibration (format: %s): %r" % (FILE_FORMAT, str(d)[:200]))
        if d.get("version") != FILE_VERSION:
            raise ValueError("hawk calibration version %r, this code reads version %d (run calibrate_hawk again)"
                             % (d.get("version"), FILE_VERSION))
        spots = d.get("spots")
        if not isinstance(spots, list) or not spots:
            raise ValueError("hawk calibration: spots must be a non-empty list, got %r" % (spots,))
        for i, s in enumerate(spots):
            if not isinstance(s, dict) or set(s) != {"commanded", "measured"}:
                raise ValueError("hawk calibration: spot %d must be {commanded: [x, y], measured: [x, y]}, got %r" % (i, s))
        if d.get("frame", "map") != "map":
            raise ValueError("hawk calibration: frame must be map, got %r" % (d.get("frame"),))
        return cls([s["commanded"] for s in spots], [s["measured"] for s in spots], d.get("camera"),
                   d.get("frame", "map"), d.get("info"))

    def save(self, path):
        tmp = path + ".tmp"
        with open(tmp, "w") as f:
            f.write("# Hawk calibration, written by calibrate_hawk (rats_perception.hawk_correction.Calibration):\n"
                    "# per marked spot the commanded map (x, y) and Hawk's uncorrected measurement (m);\n"
                    "# the correction model (~correction: tps | thesis | quadratic | none) is fitted at load.\n")
            yaml.safe_dump(self.to_dict(), f, default_flow_style=None, sort_keys=False)
        os.replace(tmp, path)

    @classmethod
    def load(cls, path):
        with open(path) as f:
            try:
                d = yaml.safe_load(f)
            except yaml.YAMLError as e:
                raise ValueError("hawk calibration %s: not YAML (%s)" % (path, e))
        return cls.from_dict(d)
