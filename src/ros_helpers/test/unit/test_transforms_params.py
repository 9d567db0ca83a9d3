"""ros_helpers.transforms (the one quaternion / rpy / matrix helper) and ros_helpers.params (the one typed
~param loader), without a master."""
import math
from types import SimpleNamespace as NS

import numpy as np
import pytest

from ros_helpers import transforms as tr
from ros_helpers.params import load_params, typed


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_quaternion_to_matrix_normalises_and_refuses_zero_or_nan():
    q = (0.0, 0.0, math.sin(0.25), math.cos(0.25))
    np.testing.assert_allclose(tr.quat_to_matrix(q), rot_z(0.5), atol=1e-12)
    np.testing.assert_allclose(tr.quat_to_matrix([3 * v for v in q]), rot_z(0.5), atol=1e-12)
    np.testing.assert_allclose(tr.quat_to_matrix(NS(x=q[0], y=q[1], z=q[2], w=q[3])), rot_z(0.5), atol=1e-12)
    for bad in ((0, 0, 0, 0), (0, 0, float("nan"), 1), (1, 2, 3), "abcd"):
        with pytest.raises(ValueError):
            tr.quat_to_matrix(bad)


def test_rpy_is_rz_ry_rx_and_round_trips():
    r, p, y = 0.3, -0.7, 2.1
    R = tr.rpy_to_matrix((r, p, y))
    np.testing.assert_allclose(R, rot_z(y) @ rot_y(p) @ rot_x(r), atol=1e-12)
    np.testing.assert_allclose(tr.matrix_to_rpy(R), (r, p, y), atol=1e-12)
    # gimbal lock: any split of the turn is right; the matrix must come back
    R = tr.rpy_to_matrix((0.4, math.pi / 2, 0.1))
    np.testing.assert_allclose(tr.rpy_to_matrix(tr.matrix_to_rpy(R)), R, atol=1e-9)
    with pytest.raises(ValueError):
        tr.rpy_to_matrix((0, float("inf"), 0))


def test_matrix_to_quaternion_round_trip_with_w_non_negative():
    rng = np.random.default_rng(3)
    for _ in range(50):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        got = tr.matrix_to_quat(tr.quat_to_matrix(q))
        assert got[3] >= 0.0
        np.testing.assert_allclose(np.abs(np.dot(got, q)), 1.0, atol=1e-9)   # same rotation (±q)


def test_transform_and_message_matrices_and_yaw():
    q = tr.yaw_quat(0.5)
    T = tr.transform_matrix((1, 2, 3), q)
    np.testing.assert_allclose(T[:3, :3], rot_z(0.5), atol=1e-12)
    np.testing.assert_allclose(T[:3, 3], (1, 2, 3))
    np.testing.assert_allclose(T[3], (0, 0, 0, 1))
    quat = NS(x=q[0], y=q[1], z=q[2], w=q[3])
    transform = NS(translation=NS(x=1, y=2, z=3), rotation=quat)
    pose = NS(position=NS(x=1, y=2, z=3), orientation=quat)
    np.testing.assert_allclose(tr.msg_matrix(transform), T)
    np.testing.assert_allclose(tr.msg_matrix(pose), T)
    assert tr.yaw_of_quat(quat) == pytest.approx(0.5)
    assert tr.yaw_of_quat(tr.yaw_quat(-3.0)) == pytest.approx(-3.0)


def test_typed_params_take_their_defaults_type():
    store = {"~a": 2, "~b": "0.5", "~flag": "false", "~xs": [1, 2], "~name": 7, "~n": 3.0, "~d": {"k": 1}}
    got = load_params({"a": 1.0, "b": 1.0, "flag": True, "xs": [0.0, 0.0], "name": "x", "n": 1, "d": {},
                       "missing": 4.5, "none": None}, "~", lambda k, v: store.get(k, v))
    assert got == {"a": 2.0, "b": 0.5, "flag": False, "xs": [1.0, 2.0], "name": "7", "n": 3, "d": {"k": 1},
                   "missing": 4.5, "none": None}
    assert isinstance(got["a"], float) and isinstance(got["n"], int) and got["flag"] is False
    assert load_params({"v": 1.0}, "~gripper/", lambda k, v: {"~gripper/v": 3}.get(k, v)) == {"v": 3.0}


@pytest.mark.parametrize("value,default", [("fast", 1.0), ("maybe", True), (2.5, 3), ("a", [0.0]),
                                           (True, 1.0), (["x"], [0.0])])
def test_a_bad_param_names_itself(value, default):
    with pytest.raises(ValueError, match="parameter ~p"):
        typed("~p", value, default)
