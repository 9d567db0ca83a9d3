"""Rotations and poses, one copy for every package (ROS-free; scipy's ``Rotation`` does the math).

Quaternions are ``(x, y, z, w)`` (the ROS / tf order), rpy is ROS's ``[roll, pitch, yaw]`` (rad)
with R = Rz(yaw) Ry(pitch) Rx(roll) (URDF, REP-103), poses are 4x4 numpy arrays, positions in m.
A quaternion is normalised before use; a zero or non-finite one raises ValueError.

    from ros_helpers.transforms import quat_to_matrix, transform_matrix, msg_matrix, yaw_of_quat
    R = quat_to_matrix((0, 0, s, c))                 # 3x3
    T = transform_matrix((x, y, z), (qx, qy, qz, qw))   # 4x4
    T = msg_matrix(tf_msg.transform)                 # geometry_msgs Transform or Pose -> 4x4
"""
import math

import numpy as np
from scipy.spatial.transform import Rotation

_EPS = 1e-9


def _quat(q):
    """(x, y, z, w) of a sequence or of a message with x, y, z, w; ValueError when unusable."""
    if hasattr(q, "w"):
        q = (q.x, q.y, q.z, q.w)
    try:
        q = np.asarray(q, dtype=float).reshape(4)
    except (TypeError, ValueError):
        raise ValueError("a quaternion is 4 numbers (x, y, z, w), got %r" % (q,))
    if not np.all(np.isfinite(q)):
        raise ValueError("quaternion %r is not finite" % (tuple(q),))
    if np.linalg.norm(q) < _EPS:
        raise ValueError("zero quaternion")
    return q


def quat_to_matrix(q):
    """3x3 rotation of a quaternion (x, y, z, w), normalised first."""
    return Rotation.from_quat(_quat(q)).as_matrix()


def matrix_to_quat(R):
    """Unit quaternion (x, y, z, w) of a 3x3 rotation (or of a 4x4 pose's rotation), w >= 0."""
    q = Rotation.from_matrix(np.asarray(R, dtype=float)[:3, :3]).as_quat()
    return tuple(float(v) for v in (-q if q[3] < 0 else q))


def rpy_to_matrix(rpy):
    """3x3 R = Rz(yaw) Ry(pitch) Rx(roll) of ``[roll, pitch, yaw]`` (rad)."""
    rpy = np.asarray(rpy, dtype=float).reshape(3)
    if not np.all(np.isfinite(rpy)):
        raise ValueError("rpy %r is not finite" % (tuple(rpy),))
    return Rotation.from_euler("xyz", rpy).as_matrix()   # extrinsic x, y, z = Rz Ry Rx


def matrix_to_rpy(R):
    """``(roll, pitch, yaw)`` of a 3x3 rotation (inverse of :func:`rpy_to_matrix`)."""
    R = np.asarray(R, dtype=float)[:3, :3]
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < _EPS:          # gimbal lock: all of the turn in yaw
        return 0.0, pitch, math.atan2(-R[0, 1], R[1, 1])
    return math.atan2(R[2, 1], R[2, 2]), pitch, math.atan2(R[1, 0], R[0, 0])


def transform_matrix(translation, quaternion):
    """4x4 pose from (x, y, z) and a quaternion (x, y, z, w)."""
    T = np.eye(4)
    T[:3, :3] = quat_to_matrix(quaternion)
    T[:3, 3] = np.asarray(translation, dtype=float).reshape(3)
    return T


def msg_matrix(msg):
    """4x4 of a geometry_msgs Transform (translation, rotation) or Pose (position, orientation)."""
    if hasattr(msg, "translation"):
        p, q = msg.translation, msg.rotation
    else:
        p, q = msg.position, msg.orientation
    return transform_matrix((p.x, p.y, p.z), q)


def yaw_of_quat(q):
    """Yaw (rad, about z) of a quaternion (x, y, z, w) or a message with x, y, z, w."""
    x, y, z, w = (q.x, q.y, q.z, q.w) if hasattr(q, "w") else q
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_quat(yaw):
    """Quaternion (x, y, z, w) of a turn by ``yaw`` (rad) about z."""
    return 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw)
