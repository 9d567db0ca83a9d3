"""Rose's laser noise from a still robot (no ROS): what ``rosrun rats_lab calibrate_rose`` measures
and writes to ``rats_youbot/config/rose_calibration.yaml``, the file Rose's localizer loads.

Rose stands still at her start for N scans. Every beam then sees the same surface N times, so the
scan-to-scan variation is the sensor's own noise, whatever the (unknown, hand-placed) pose and
whatever the static errors (grazing walls, a constant range bias) — those stay in each beam's mean
and are not measured here. A range of beam i in scan s is modelled as the localizer does
(``rats_youbot.localization``: ``range_sigma_rel``, ``scan_bias_sigma``)::

    r[s, i] = rho[i] + b[s] + e[s, i],   b[s] ~ N(0, scan_bias_sigma),  e[s, i] ~ N(0, (range_sigma_rel rho[i])^2)

Estimate: d = r - mean over scans (per beam); b̂[s] = the median over beams of d[s] (the common
part; its own noise, ~1.25 σ_e / sqrt(beams), is removed from its variance); residual
d - b̂ has variance (range_sigma_rel rho)^2 (1 - 1/N). Beams that are not a steady surface are
left out: invalid in any scan, beside a range jump (mixed pixels, edges) or with a residual beyond
twice the sensor's specified error (± 3 % of the range, URG-04LX; SPEC §2: two readings of one
surface differ by at most 6 %), which only a beam switching between two surfaces shows.
"""
import math

import numpy as np

MIN_SCANS = 20          # fewer scans cannot separate the per-scan bias from the beams' noise
SPEC_ERROR_REL = 0.03   # the URG-04LX's specified error bound (3 % of the range, SPEC §2)


def estimate_laser_noise(scans, range_min=0.02, range_max=4.0, max_jump=0.05, spec_error_rel=SPEC_ERROR_REL):
    """{range_sigma_rel, scan_bias_sigma, scans, beams} from the ranges of a still laser.

    ``scans``: (N, B) ranges, one row per scan (NaN/inf or outside [range_min, range_max] =
    no return); ``max_jump`` (m): a beam whose mean range differs from a neighbour's by more
    lies beside an edge and is left out. Raises ValueError with fewer than MIN_SCANS scans or
    fewer than 50 steady beams."""
    r = np.asarray(scans, float)
    if r.ndim != 2 or r.shape[0] < MIN_SCANS:
        raise ValueError("need at least %d scans of equal length, got shape %s" % (MIN_SCANS, r.shape))
    n = r.shape[0]
    ok = np.all(np.isfinite(r) & (r > range_min) & (r < range_max), axis=0)
    rho = np.full(r.shape[1], np.nan)
    rho[ok] = np.mean(r[:, ok], axis=0)
    with np.errstate(invalid="ignore"):
        edge = ~(np.abs(np.diff(rho)) <= max_jump)   # a jump, or beside a beam without returns
    ok[1:] &= ~edge
    ok[:-1] &= ~edge
    d = r[:, ok] - rho[ok]
    if d.shape[1] >= 50:
        b = np.median(d, axis=1)
        steady = np.all(np.abs(d - b[:, None]) <= 2.0 * spec_error_rel * rho[ok], axis=0)
        d, rho_ok = d[:, steady], rho[ok][steady]
    else:
        rho_ok = rho[ok]
    if d.shape[1] < 50:
        raise ValueError("only %d steady beams (need 50): is the laser still and seeing walls?" % d.shape[1])
    b = np.median(d, axis=1)                         # the common part of each scan
    rel = (d - b[:, None]) / rho_ok                  # the beams' own noise, relative
    sigma_rel = float(np.sqrt(np.mean(rel ** 2) * n / (n - 1.0)))
    # the median of B beams carries ~ (pi/2) sigma_e^2 / B of their noise: remove it
    var_b = float(np.var(b, ddof=1)) - (math.pi / 2.0) * float(np.mean((sigma_rel * rho_ok) ** 2)) / d.shape[1]
    return {"range_sigma_rel": sigma_rel, "scan_bias_sigma": math.sqrt(max(var_b, 0.0)),
            "scans": int(n), "beams": int(d.shape[1])}


def calibration_doc(noise, placement_sigma_xy, placement_sigma_yaw_deg, info):
    """The rose_calibration.yaml document: ``localization`` (keys of
    rats_youbot.localization.LOCALIZATION_DEFAULTS, loaded into Rose's ~localization/) and ``info``
    (how it was made). The start pose's σ is the operator's stated placement accuracy."""
    for name, v in (("placement_sigma_xy", placement_sigma_xy), ("placement_sigma_yaw_deg", placement_sigma_yaw_deg)):
        if not (float(v) > 0.0 and math.isfinite(float(v))):
            raise ValueError("%s must be > 0, got %r" % (name, v))
    return {"localization": {"range_sigma_rel": round(float(noise["range_sigma_rel"]), 5),
                             "scan_bias_sigma": round(float(noise["scan_bias_sigma"]), 5),
                             "init_sigma_xy": float(placement_sigma_xy),
                             "init_sigma_yaw_deg": float(placement_sigma_yaw_deg)},
            "calibration_info": dict(info, scans=int(noise["scans"]), beams=int(noise["beams"]))}


HEADER = """\
# Rose's localization calibration, written by `rosrun rats_lab calibrate_rose`
# (rats_lab.ros_io.calibrate_rose, estimator rats_youbot.laser_calibration). youbot.launch loads it
# into rose's private namespace, so `localization` overrides rats_youbot.localization's defaults:
#   range_sigma_rel     1 (relative): laser range noise sigma / range          (measured)
#   scan_bias_sigma     m: sigma of a range offset common to a whole scan      (measured)
#   init_sigma_xy       m: 1 sigma per axis of Rose's start pose               (stated: the operator's
#                       tape-measure accuracy when putting Rose on her start mark; ~placement_sigma_xy)
#   init_sigma_yaw_deg  deg: 1 sigma of her start yaw                          (stated; ~placement_sigma_yaw_deg)
# measured = Rose standing still at her start, the scan-to-scan spread of every steady beam;
# nothing here is read from the simulator's configuration.
"""


def write_calibration(path, doc):
    import yaml
    with open(path, "w") as f:
        f.write(HEADER)
        yaml.safe_dump(doc, f, default_flow_style=False, sort_keys=False)
