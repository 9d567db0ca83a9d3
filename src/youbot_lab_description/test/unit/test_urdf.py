"""The generated URDF: arm chain equals the geometry file (FK of the URDF loaded in
pybullet vs an independent PyKDL chain built from the yaml), names, limits, sensor frames."""
import math
import os
import tempfile
import xml.etree.ElementTree as ET

import numpy as np
import pybullet as pb
import pytest

from youbot_lab_description import urdf

PyKDL = pytest.importorskip("PyKDL")
GEO = urdf.load_geometry()


def kdl_chain(geo):
    chain = PyKDL.Chain()
    for j in geo["joints"]:
        origin = PyKDL.Frame(PyKDL.Rotation.RPY(*j["rpy"]), PyKDL.Vector(*j["xyz"]))
        joint = PyKDL.Joint(j["name"], PyKDL.Vector(0, 0, 0), PyKDL.Vector(*j["axis"]), PyKDL.Joint.RotAxis)
        # URDF semantics: child = parent * origin * Rot(axis, q): the joint sits at the origin frame
        chain.addSegment(PyKDL.Segment(PyKDL.Joint(PyKDL.Joint.Fixed), origin))
        chain.addSegment(PyKDL.Segment(joint, PyKDL.Frame.Identity()))
    tool = geo["tool"]
    chain.addSegment(PyKDL.Segment(PyKDL.Joint(PyKDL.Joint.Fixed),
                                   PyKDL.Frame(PyKDL.Rotation.RPY(*tool["rpy"]), PyKDL.Vector(*tool["xyz"]))))
    return chain


def kdl_fk(chain, q):
    arr = PyKDL.JntArray(len(q))
    for i, v in enumerate(q):
        arr[i] = v
    f = PyKDL.Frame()
    PyKDL.ChainFkSolverPos_recursive(chain).JntToCart(arr, f)
    t = np.eye(4)
    for r in range(3):
        for c in range(3):
            t[r, c] = f.M[r, c]
        t[r, 3] = f.p[r]
    return t


@pytest.fixture(scope="module")
def loaded():
    client = pb.connect(pb.DIRECT)
    out = {}
    with tempfile.TemporaryDirectory() as d:
        for robot in ("rose", "dummy"):
            path = os.path.join(d, robot + ".urdf")
            with open(path, "w") as f:
                f.write(urdf.robot_urdf(robot, GEO))
            body = pb.loadURDF(path, useFixedBase=True, physicsClientId=client)
            idx = {}
            for i in range(pb.getNumJoints(body, physicsClientId=client)):
                info = pb.getJointInfo(body, i, physicsClientId=client)
                idx[info[1].decode()] = i
                idx["link:" + info[12].decode()] = i
            out[robot] = (body, idx)
        yield client, out
    pb.disconnect(client)


def link_pose(client, body, i):
    ls = pb.getLinkState(body, i, computeForwardKinematics=True, physicsClientId=client)
    t = np.eye(4)
    t[:3, :3] = np.array(pb.getMatrixFromQuaternion(ls[5])).reshape(3, 3)
    t[:3, 3] = ls[4]
    return t


@pytest.mark.parametrize("robot", ["rose", "dummy"])
def test_arm_chain_equals_geometry_file(loaded, robot):
    client, bodies = loaded
    body, idx = bodies[robot]
    chain = kdl_chain(GEO)
    rng = np.random.default_rng(3)
    lims = [(j["lower"], j["upper"]) for j in GEO["joints"]]
    base = link_pose(client, body, idx["link:%s/arm_link_0" % robot]) if robot == "rose" else np.eye(4)
    samples = [GEO["candle"], GEO["fold"]] + [[rng.uniform(lo, hi) for lo, hi in lims] for _ in range(30)]
    for q in samples:
        for k, j in enumerate(GEO["joints"]):
            pb.resetJointState(body, idx[j["name"]], q[k], physicsClientId=client)
        got = np.linalg.inv(base) @ link_pose(client, body, idx["link:%s/arm_tool_link" % robot])
        want = kdl_fk(chain, q)
        assert np.allclose(got[:3, 3], want[:3, 3], atol=1e-6), (q, got[:3, 3], want[:3, 3])
        assert np.allclose(got[:3, :3], want[:3, :3], atol=1e-6)
        assert np.allclose(urdf.arm_fk(GEO, q), want, atol=1e-9)


def test_candle_height_matches_spec():
    t = urdf.arm_fk(GEO, GEO["candle"])
    assert np.allclose(t[:3, 3], [0.033, 0.0, 0.655], atol=1e-6)
    assert t[2, 2] > 0.999  # tool z straight up


def parse(robot):
    return ET.fromstring(urdf.robot_urdf(robot, GEO))


@pytest.mark.parametrize("robot", ["rose", "dummy"])
def test_names_limits_and_prefixes(robot):
    root = parse(robot)
    links = [l.get("name") for l in root.findall("link")]
    assert all(n.startswith(robot + "/") for n in links), links
    joints = {j.get("name"): j for j in root.findall("joint")}
    for j in GEO["joints"]:
        el = joints[j["name"]]  # unprefixed joint names, as in the driver's joint_states
        assert el.get("type") == "revolute"
        lim = el.find("limit")
        assert float(lim.get("lower")) == pytest.approx(j["lower"], abs=1e-9)
        assert float(lim.get("upper")) == pytest.approx(j["upper"], abs=1e-9)
        assert float(lim.get("velocity")) == pytest.approx(math.pi / 2, abs=1e-9)
        assert el.find("parent").get("link") == robot + "/" + j["parent"]
    for f in ("gripper_finger_joint_l", "gripper_finger_joint_r"):
        el = joints[f]
        assert el.get("type") == "prismatic"
        lim = el.find("limit")
        assert (float(lim.get("lower")), float(lim.get("upper"))) == (0.0, 0.0115)
    # root link has no inertia (KDL / robot_state_publisher would complain)
    child_links = {j.find("child").get("link") for j in root.findall("joint")}
    roots = [l for l in root.findall("link") if l.get("name") not in child_links]
    assert len(roots) == 1 and roots[0].find("inertial") is None
    # every other link has an inertial (pybullet would give it 1 kg)
    assert all(l.find("inertial") is not None for l in root.findall("link") if l is not roots[0])


def test_rose_base_and_sensor_frames(loaded):
    client, bodies = loaded
    body, idx = bodies["rose"]
    for k, j in enumerate(GEO["joints"]):
        pb.resetJointState(body, idx[j["name"]], GEO["candle"][k], physicsClientId=client)
    base_link = link_pose(client, body, idx["link:rose/base_link"])
    laser = link_pose(client, body, idx["link:rose/laser_link"])
    assert 0.17 <= laser[2, 3] <= 0.23 and laser[0, 3] > 0.2       # front of the plate, ~0.2 m high
    assert np.allclose(laser[:3, 0], [1, 0, 0], atol=1e-9)         # looking forward
    arm0 = link_pose(client, body, idx["link:rose/arm_link_0"])
    assert arm0[2, 3] == pytest.approx(0.15, abs=1e-6)             # arm on the plate
    assert base_link is not None
    eye = link_pose(client, body, idx["link:rose/eye_rgb_optical_frame"])
    z = eye[:3, 2]
    assert z[2] < -0.95 and z[0] > 0.1                             # looking down, tilted forward
    assert math.degrees(math.acos(-z[2])) == pytest.approx(12.0, abs=0.01)
    # every view ray (45 deg vertical, 58 deg horizontal FOV) reaches the floor beyond 0.85 m
    h = eye[2, 3]
    tan_h, tan_v = math.tan(math.radians(29)), math.tan(math.radians(22.5))
    for u in np.linspace(-tan_h, tan_h, 9):
        for v in np.linspace(-tan_v, tan_v, 9):
            ray = eye[:3, :3] @ np.array([u, v, 1.0])
            ray /= np.linalg.norm(ray)
            assert h / -ray[2] >= 0.85
    # the image's top looks forward (optical -y = base +x), image right = base -y
    assert eye[0, 1] < -0.9 and eye[1, 0] < -0.99


def test_unknown_robot_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown robot"):
        urdf.robot_urdf("hawk", GEO)
