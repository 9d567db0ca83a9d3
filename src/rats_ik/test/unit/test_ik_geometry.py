"""THE geometry file: YoubotArm() defaults equal it, and FK equals a KDL chain built from it
independently with PyKDL (URDF semantics) to 1e-9."""
import copy

import numpy as np
import PyKDL
import pytest
import yaml

import rats_ik
from youbot_lab_description import geometry
from rats_ik_testutil import arm, geo_raw, random_q  # noqa: F401 (fixtures)


def kdl_chain_from_yaml(geo):
    """URDF semantics, as kdl_parser builds it: Segment(Joint(origin.p, origin.M * axis), origin)."""
    chain = PyKDL.Chain()
    for j in geo["joints"]:
        origin = PyKDL.Frame(PyKDL.Rotation.RPY(*j["rpy"]), PyKDL.Vector(*j["xyz"]))
        joint = PyKDL.Joint(j["name"], origin.p, origin.M * PyKDL.Vector(*j["axis"]), PyKDL.Joint.RotAxis)
        chain.addSegment(PyKDL.Segment(j["child"], joint, origin))
    tool = geo["tool"]
    chain.addSegment(PyKDL.Segment(geo["tool_frame"], PyKDL.Joint(PyKDL.Joint.Fixed),
                                   PyKDL.Frame(PyKDL.Rotation.RPY(*tool["rpy"]), PyKDL.Vector(*tool["xyz"]))))
    return chain


def kdl_fk(solver, q):
    jq = PyKDL.JntArray(5)
    for i in range(5):
        jq[i] = q[i]
    f = PyKDL.Frame()
    assert solver.JntToCart(jq, f) >= 0
    T = np.eye(4)
    for r in range(3):
        for c in range(3):
            T[r, c] = f.M[r, c]
        T[r, 3] = f.p[r]
    return T


def test_defaults_equal_the_yaml(arm, geo_raw):
    j = geo_raw["joints"]
    assert np.array_equal(arm.lower, [x["lower"] for x in j])
    assert np.array_equal(arm.upper, [x["upper"] for x in j])
    assert np.array_equal(arm.candle, geo_raw["candle"])
    assert np.allclose(arm.fold, geo_raw["fold"], atol=0, rtol=0)
    p = arm.params
    assert (p["j2_x"], p["j2_z"]) == tuple(j[1]["xyz"][::2])
    assert (p["a2"], p["a3"], p["d5"], p["tool_z"]) == (j[2]["xyz"][2], j[3]["xyz"][2], j[4]["xyz"][2],
                                                       geo_raw["tool"]["xyz"][2])
    assert p["base_z"] == j[0]["xyz"][2]
    # and rats_ik.arm_params() builds the very same arm
    built = rats_ik.arm_params()
    for key, value in built.items():
        assert np.array_equal(np.asarray(p[key]), np.asarray(value)), key


def test_fk_equals_independent_kdl_chain(arm, geo_raw):
    chain = kdl_chain_from_yaml(geo_raw)  # keep a reference: the solver does not
    solver = PyKDL.ChainFkSolverPos_recursive(chain)
    rng = np.random.default_rng(11)
    qs = np.vstack([random_q(rng, 2000, arm), arm.candle, arm.fold, arm.lower, arm.upper])
    Ts = arm.fk_batch(qs)
    worst = 0.0
    for q, T in zip(qs, Ts):
        ref = kdl_fk(solver, q)
        worst = max(worst, np.abs(ref - T).max())
        assert np.allclose(arm.fk(q), T, atol=0, rtol=0)  # single and batch agree exactly
    assert worst < 1e-9, worst


def test_candle_height_is_655_mm(geo_raw):
    T = rats_ik.fk(geo_raw["candle"])
    assert np.allclose(T[:3, 3], [0.033, 0.0, 0.655], atol=1e-12)
    assert np.allclose(T[:3, :3], np.eye(3), atol=1e-12)


def test_from_yaml_with_override():
    longer = rats_ik.YoubotArm.from_yaml(tool_z=0.2)
    assert longer.fk(longer.candle)[2, 3] == pytest.approx(0.655 - 0.105 + 0.2, abs=1e-12)


@pytest.mark.parametrize("mutate, match", [
    (lambda g: g["joints"][1].__setitem__("axis", [1, 0, 0]), "axis"),
    (lambda g: g["joints"][2].__setitem__("rpy", [0, 1.0, 0]), "rpy offset"),
    (lambda g: g["joints"][3].__setitem__("xyz", [0.01, 0, 0.135]), "along z"),
    (lambda g: g["joints"][0].__setitem__("lower", 7.0), "lower limit"),
    (lambda g: g["tool"].__setitem__("xyz", [0, 0.01, 0.105]), "tool point"),
    (lambda g: g["joints"].pop(), "5 arm joints"),
    (lambda g: g["joints"].__setitem__(2, [0, 0, 0.135]), r"joints\[2\] must be a mapping"),
    (lambda g: g.__setitem__("tool", 0.105), "'tool' must be a mapping"),
    (lambda g: g.__setitem__("velocity_limit", 0.0), "velocity_limit"),
    (lambda g: g.pop("velocity_limit"), "velocity_limit"),
    (lambda g: g["gripper"].__setitem__("travel", [0.0115, 0.0]), "gripper travel"),
    (lambda g: g["gripper"].__setitem__("travel", [0.0]), "gripper travel"),
    (lambda g: g["gripper"].__setitem__("joints", ["gripper_finger_joint_l"]), "gripper joints"),
    (lambda g: g.pop("gripper"), "'gripper' must be a mapping"),
])
def test_yaml_that_is_no_youbot_is_refused(tmp_path, geo_raw, mutate, match):
    g = copy.deepcopy(geo_raw)
    mutate(g)
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(g))
    with pytest.raises(ValueError, match=match):
        geometry.load(str(path))


@pytest.mark.parametrize("kw, match", [
    ({"a2": -0.1}, "a2"), ({"lower": [0, 0, 0, 0]}, "5 values"), ({"wheel": 1}, "unknown parameter"),
    ({"lower": [3, 0, -5, 0, 0], "upper": [2, 2.6, -0.01, 3.4, 5.6]}, "joint 1"),
])
def test_bad_arm_parameters(kw, match):
    with pytest.raises(ValueError, match=match):
        rats_ik.YoubotArm(**kw)


def test_overridden_limits_are_used():
    narrow = rats_ik.YoubotArm(upper=[3.0, 2.61799, -0.015708, 3.4292, 5.64159])
    q = np.array([4.0, 1.13446, -2.54818, 1.78896, 2.92343])
    assert rats_ik.YoubotArm().ik_all(rats_ik.fk(q))
    assert all(abs(s[1][0] - 4.0) > 1e-3 for s in narrow.ik_all(rats_ik.fk(q)))


def test_fk_equals_the_urdf_chain(arm):
    """The URDF (youbot_lab_description generates it from the same file; lab_sim and
    robot_state_publisher load it) and rats_ik agree."""
    from youbot_lab_description import urdf as lab_urdf
    geo = lab_urdf.load_geometry()
    rng = np.random.default_rng(12)
    for q in random_q(rng, 200, arm):
        assert np.abs(lab_urdf.arm_fk(geo, q) - arm.fk(q)).max() < 1e-9


def test_speed_and_finger_travel_come_from_the_file(geo_raw):
    assert geometry.velocity_limit() == pytest.approx(geo_raw["velocity_limit"])
    assert rats_ik.VELOCITY_LIMIT == geometry.velocity_limit()
    assert geometry.gripper_travel() == tuple(geo_raw["gripper"]["travel"])
    d = geometry.default()
    d["velocity_limit"] = -1.0             # a copy: the next caller still gets the file's figures
    assert geometry.default()["velocity_limit"] == geo_raw["velocity_limit"]
