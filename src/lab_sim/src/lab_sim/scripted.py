"""Small helpers for lab_sim's own tests and bench (not the project's IK — that is rats_ik): a
closed-form solution for a gripper pointing straight down, and map <-> arm_link_0 transforms.
"""
import math

import numpy as np


def arm_ik(geometry, p, pitch, theta5, elbow_up=True):
    """Driver-convention joints putting the tool point at p = (x, y, z) in arm_link_0 with the
    tool z axis in the arm plane (azimuth atan2(y, x)) at `pitch` from straight up (pi = straight
    down, pi/2 = horizontal pointing away from the arm axis), and the candle-zero wrist angle
    theta5 (tool R = Rz(theta1) Ry(pitch) Rz(theta5)); None if out of reach or limits."""
    j = geometry["joints"]
    c = geometry["candle"]
    off_x, off_z = float(j[1]["xyz"][0]), float(j[1]["xyz"][2])
    a2, a3 = float(j[2]["xyz"][2]), float(j[3]["xyz"][2])
    d = float(j[4]["xyz"][2]) + float(geometry["tool"]["xyz"][2])
    x, y, z = p
    th1 = math.atan2(y, x)
    r = math.hypot(x, y)
    rw = r - d * math.sin(pitch) - off_x        # wrist point relative to j2, in the arm plane
    zw = z - d * math.cos(pitch) - off_z
    cos3 = (rw * rw + zw * zw - a2 * a2 - a3 * a3) / (2 * a2 * a3)
    if cos3 < -1 - 1e-12 or cos3 > 1 + 1e-12:
        return None
    cos3 = max(-1.0, min(1.0, cos3))
    th3 = math.atan2(math.sqrt(1 - cos3 * cos3), cos3) * (1 if elbow_up else -1)
    th2 = math.atan2(rw, zw) - math.atan2(a3 * math.sin(th3), a2 + a3 * math.cos(th3))
    th4 = pitch - th2 - th3
    lims = [(float(jj["lower"]), float(jj["upper"])) for jj in j]

    def fit(v, k):
        for n in (0, -1, 1, -2, 2):
            w = v + 2 * math.pi * n
            if lims[k][0] <= w <= lims[k][1]:
                return w
        return None
    q = [fit(c[0] - th1, 0), fit(c[1] + th2, 1), fit(c[2] + th3, 2), fit(c[3] + th4, 3),
         fit(c[4] - theta5, 4)]
    if any(v is None for v in q):
        return None
    return dict(zip([jj["name"] for jj in j], q))


def down_ik(geometry, p, yaw=0.0, elbow_up=True):
    """arm_ik with the tool z axis straight down and the tool x axis at azimuth `yaw` (mod pi)."""
    th1 = math.atan2(p[1], p[0])
    for flip in (0.0, math.pi, -math.pi):
        q = arm_ik(geometry, p, math.pi, th1 + math.pi - yaw + flip, elbow_up)
        if q is not None:
            return q
    return None


def to_frame(t_frame, p_map):
    """Point p_map (map) expressed in a frame whose pose in map is t_frame (4x4)."""
    return (np.linalg.inv(t_frame) @ np.append(np.asarray(p_map, float), 1.0))[:3]
