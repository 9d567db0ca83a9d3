"""Small helpers for lab_sim's own tests and bench (not the project's IK — that is rats_ik): a
closed-form solution for a gripper pointing straight down, and map <-> arm_link_0 transforms.
"""
import math

import numpy as np


def down_ik(geometry, p, yaw=0.0, elbow_up=True):
    """Driver-convention joints putting the tool point at p = (x, y, z) in arm_link_0 with the
    tool z axis pointing straight down and the tool x axis at azimuth `yaw` (mod pi), or None if
    out of reach / limits. Uses the geometry file's numbers (j2 offset, link lengths, d45)."""
    j = geometry["joints"]
    c = geometry["candle"]
    off_x, off_z = float(j[1]["xyz"][0]), float(j[1]["xyz"][2])
    a2, a3 = float(j[2]["xyz"][2]), float(j[3]["xyz"][2])
    d = float(j[4]["xyz"][2]) + float(geometry["tool"]["xyz"][2])
    x, y, z = p
    th1 = math.atan2(y, x)
    r = math.hypot(x, y)
    rw, zw = r - off_x, z + d - off_z          # wrist point relative to j2, in the arm plane
    dist2 = rw * rw + zw * zw
    cos3 = (dist2 - a2 * a2 - a3 * a3) / (2 * a2 * a3)
    if cos3 < -1 - 1e-12 or cos3 > 1 + 1e-12:
        return None
    cos3 = max(-1.0, min(1.0, cos3))
    th3 = math.atan2(math.sqrt(1 - cos3 * cos3), cos3) * (1 if elbow_up else -1)
    # angles from vertical: phi2 = th2, link 3 at th2 + th3
    th2 = math.atan2(rw, zw) - math.atan2(a3 * math.sin(th3), a2 + a3 * math.cos(th3))
    th4 = math.pi - th2 - th3
    th5 = th1 + math.pi - yaw
    q = [c[0] - th1, c[1] + th2, c[2] + th3, c[3] + th4, None]
    names = [jj["name"] for jj in j]
    lims = [(float(jj["lower"]), float(jj["upper"])) for jj in j]

    def fit(v, k):
        for n in range(-3, 4):
            w = v + 2 * math.pi * n
            if lims[k][0] <= w <= lims[k][1]:
                return w
        return None
    q[0] = fit(q[0], 0)
    if q[0] is None:
        return None
    for k in (1, 2, 3):
        q[k] = fit(q[k], k)
        if q[k] is None:
            return None
    for flip in (0.0, math.pi, -math.pi):
        v = fit(c[4] - (th5 + flip), 4)
        if v is not None:
            q[4] = v
            break
    if q[4] is None:
        return None
    return dict(zip(names, q))


def to_frame(t_frame, p_map):
    """Point p_map (map) expressed in a frame whose pose in map is t_frame (4x4)."""
    return (np.linalg.inv(t_frame) @ np.append(np.asarray(p_map, float), 1.0))[:3]
