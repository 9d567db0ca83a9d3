"""Plain-URDF generator for the lab's youBots (SPEC §2), no xacro.

The arm chain is written from the description's geometry file (``config/youbot_arm.yaml``: joint origins,
axes, driver-convention limits) so that the URDF and the IK share one set of numbers. Link names
carry the robot's prefix (``rose/arm_link_0``); joint names stay unprefixed (``arm_joint_1``,
``gripper_finger_joint_l``) like the real driver's joint_states, so robot_state_publisher maps the
bridge's joint_states onto prefixed tf frames without tf_prefix.

    python3 -m youbot_lab_description.urdf rose > rose.urdf     # or: dummy

Robots:
* ``rose``: ``rose/base_footprint`` (floor, REP-105) → chassis 0.59×0.38×0.14 m with the sensor
  plate 0.60×0.396 m on top (0.15 m), the arm on the plate, the Hokuyo ``rose/laser_link`` at the
  front of the plate (≈0.2 m, x forward) and the gripper XTion ``rose/eye_rgb_optical_frame``.
* ``dummy``: the arm alone, root ``dummy/arm_link_0`` (mounted on the table by the world).
"""
import math
import sys
from xml.sax.saxutils import escape

import numpy as np

from ros_helpers.transforms import matrix_to_rpy, rpy_to_matrix
from youbot_lab_description import geometry as description_geometry

# --- base figures (SPEC §2), metres --------------------------------------------------------
BASE_SIZE = (0.59, 0.38, 0.14)          # chassis incl. wheels: length, width, top height
PLATE_SIZE = (0.60, 0.396, 0.01)        # sensor plate on top of the chassis
PLATE_TOP = 0.15                         # plate top above the floor = arm mounting surface
CHASSIS_CLEARANCE = 0.03                 # chassis box starts this far above the floor
WHEEL_RADIUS = 0.0475
WHEEL_BASE_X = 0.47                      # front-rear wheel distance
WHEEL_BASE_Y = 0.30                      # left-right wheel distance
ARM_MOUNT_X = 0.143                      # arm_link_0 ahead of the base centre (youBot figure)
LASER_XYZ = (0.28, 0.0, 0.20)            # Hokuyo at the front of the plate, ~0.2 m high
# Gripper XTion (thesis 5.3.2, SPEC §2): on the gripper, beyond the fingertips, tilted 12° from
# straight down towards base +x when the arm is in candle; in candle the camera is ~0.86 m above
# the floor so every view ray is longer than the XTion's 0.8 m minimum.
EYE_TILT_DEG = 12.0
EYE_OFFSET_CANDLE = (0.05, 0.0, 0.05)   # camera centre relative to the tool point, in arm_link_0 axes (candle)

# --- arm masses (kg; youBot figures rounded) and collision radii (m) ------------------------
LINK_MASS = {0: 0.96, 1: 1.39, 2: 1.32, 3: 0.82, 4: 0.77, 5: 0.50}
LINK_RADIUS = {0: 0.07, 1: 0.05, 2: 0.035, 3: 0.03, 4: 0.03, 5: 0.03}
FINGER_SIZE = (0.016, 0.008, 0.045)      # along tool x (width), y (thickness), z (length)
FINGER_MASS = 0.02
FINGER_EFFORT = 10.0                     # N per finger (SPEC §10 probe: 2..20 N)
FINGER_VELOCITY = 0.02                   # m/s
ARM_EFFORT = 30.0                        # N·m per joint
PALM_SIZE = (0.04, 0.08, 0.04)


def default_geometry_path():
    """Path of this package's config/youbot_arm.yaml (its share directory)."""
    return description_geometry.default_path()


def load_geometry(path=None):
    """config/youbot_arm.yaml, checked by youbot_lab_description.geometry.load (ValueError naming a bad entry)."""
    return description_geometry.load(path) if path else description_geometry.default()


# --- small transform helpers ---------------------------------------------------------------
def rot_rpy(r, p, y):
    """URDF R = Rz(y) Ry(p) Rx(r) (ros_helpers.transforms.rpy_to_matrix)."""
    return rpy_to_matrix((r, p, y))


def rot_axis(axis, q):
    a = np.asarray(axis, float)
    a = a / np.linalg.norm(a)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(q) * k + (1 - math.cos(q)) * k @ k


rpy_of = matrix_to_rpy  # URDF rpy (R = Rz(y) Ry(p) Rx(r)) of a rotation matrix


def homogeneous(rot=None, xyz=(0, 0, 0)):
    t = np.eye(4)
    if rot is not None:
        t[:3, :3] = rot
    t[:3, 3] = xyz
    return t


def arm_fk(geometry, q, upto="tool"):
    """4x4 pose of arm_link_i (upto=i, 1..5) or of the tool point (upto='tool') in arm_link_0,
    for driver-convention joints q (5 values). Pure URDF semantics: the reference for tests."""
    t = np.eye(4)
    for i, j in enumerate(geometry["joints"]):
        t = t @ homogeneous(rot_rpy(*j["rpy"]), j["xyz"]) @ homogeneous(rot_axis(j["axis"], q[i]))
        if upto == i + 1:
            return t
    tool = geometry["tool"]
    return t @ homogeneous(rot_rpy(*tool["rpy"]), tool["xyz"])


# --- URDF text -----------------------------------------------------------------------------
def _f(values):
    return " ".join("%.12g" % v for v in values)


def _inertial(mass, size, xyz=(0, 0, 0)):
    lx, ly, lz = size
    ixx = mass * (ly ** 2 + lz ** 2) / 12.0
    iyy = mass * (lx ** 2 + lz ** 2) / 12.0
    izz = mass * (lx ** 2 + ly ** 2) / 12.0
    return ('    <inertial><origin xyz="%s" rpy="0 0 0"/><mass value="%.6g"/>'
            '<inertia ixx="%.6g" ixy="0" ixz="0" iyy="%.6g" iyz="0" izz="%.6g"/></inertial>\n'
            % (_f(xyz), mass, ixx, iyy, izz))


def _box(size, xyz=(0, 0, 0), rpy=(0, 0, 0), material="grey", collision=True):
    geo = '<geometry><box size="%s"/></geometry>' % _f(size)
    s = '    <visual><origin xyz="%s" rpy="%s"/>%s<material name="%s"/></visual>\n' % (
        _f(xyz), _f(rpy), geo, material)
    if collision:
        s += '    <collision><origin xyz="%s" rpy="%s"/>%s</collision>\n' % (_f(xyz), _f(rpy), geo)
    return s


def _cylinder(radius, length, xyz=(0, 0, 0), rpy=(0, 0, 0), material="orange", collision=True):
    geo = '<geometry><cylinder radius="%.6g" length="%.6g"/></geometry>' % (radius, length)
    s = '    <visual><origin xyz="%s" rpy="%s"/>%s<material name="%s"/></visual>\n' % (
        _f(xyz), _f(rpy), geo, material)
    if collision:
        s += '    <collision><origin xyz="%s" rpy="%s"/>%s</collision>\n' % (_f(xyz), _f(rpy), geo)
    return s


def _segment(p, radius, material="orange"):
    """A cylinder from the link origin to point p (the next joint), for visuals and collisions."""
    p = np.asarray(p, float)
    length = float(np.linalg.norm(p))
    if length < 1e-6:
        return _cylinder(radius, 0.02, material=material)
    z = p / length
    # rotation taking +z onto z
    pitch = math.acos(max(-1.0, min(1.0, z[2])))
    yaw = math.atan2(z[1], z[0])
    return _cylinder(radius, length, xyz=p / 2, rpy=(0, pitch, yaw), material=material)


def _link(name, body="", root=False):
    if root:  # KDL (robot_state_publisher) does not accept an inertia on the root link
        body = "".join(l + "\n" for l in body.splitlines() if "<inertial>" not in l)
    elif "<inertial>" not in body:  # pybullet would give an inertia-less link 1 kg
        body = _inertial(0.001, (0.01, 0.01, 0.01)) + body
    return '  <link name="%s">\n%s  </link>\n' % (escape(name), body)


def _joint(name, jtype, parent, child, xyz=(0, 0, 0), rpy=(0, 0, 0), axis=None, limit=None):
    s = '  <joint name="%s" type="%s">\n    <parent link="%s"/><child link="%s"/>\n' % (
        escape(name), jtype, escape(parent), escape(child))
    s += '    <origin xyz="%s" rpy="%s"/>\n' % (_f(xyz), _f(rpy))
    if axis is not None:
        s += '    <axis xyz="%s"/>\n' % _f(axis)
    if limit is not None:
        s += ('    <limit lower="%.12g" upper="%.12g" effort="%.6g" velocity="%.12g"/>\n'
              % (limit[0], limit[1], limit[2], limit[3]))
        s += '    <dynamics damping="%.6g" friction="0"/>\n' % limit[4]
    return s + "  </joint>\n"


MATERIALS = """  <material name="grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="dark"><color rgba="0.1 0.1 0.1 1"/></material>
  <material name="orange"><color rgba="1.0 0.55 0.1 1"/></material>
  <material name="alu"><color rgba="0.75 0.75 0.78 1"/></material>
"""


def eye_mount(geometry):
    """(xyz, rpy) of the eye optical frame in arm_link_5, chosen so that in candle the camera is
    EYE_OFFSET_CANDLE from the tool point and looks down, tilted EYE_TILT_DEG towards +x
    (REP-103 optical: z forward, x right, y down; image top = forward)."""
    t5 = arm_fk(geometry, geometry["candle"], upto=5)
    tool = arm_fk(geometry, geometry["candle"], upto="tool")
    s, c = math.sin(math.radians(EYE_TILT_DEG)), math.cos(math.radians(EYE_TILT_DEG))
    z = np.array([s, 0.0, -c])
    y = np.array([-c, 0.0, -s])
    x = np.cross(y, z)
    desired = homogeneous(np.column_stack([x, y, z]), tool[:3, 3] + np.asarray(EYE_OFFSET_CANDLE))
    rel = np.linalg.inv(t5) @ desired
    return rel[:3, 3], rpy_of(rel[:3, :3])


def arm_urdf(prefix, geometry, mount_parent=None, mount_xyz=(0, 0, 0), camera=False):
    """URDF fragment: arm_link_0 (fixed to mount_parent if given) .. arm_link_5, the tool link,
    palm and two fingers; optionally the gripper camera links."""
    p = prefix + "/"
    out = ""
    r0 = LINK_RADIUS[0]
    out += _link(p + "arm_link_0", _inertial(LINK_MASS[0], (0.14, 0.14, 0.07), (0, 0, 0.035))
                 + _cylinder(r0, 0.07, xyz=(0, 0, 0.035), material="dark"), root=not mount_parent)
    if mount_parent:
        out += _joint(prefix + "_arm_mount_joint", "fixed", mount_parent, p + "arm_link_0", xyz=mount_xyz)
    joints = geometry["joints"]
    vel = float(geometry["velocity_limit"])
    for i, j in enumerate(joints):
        idx = i + 1
        nxt = joints[i + 1]["xyz"] if i + 1 < len(joints) else [0, 0, 0.05]
        radius = LINK_RADIUS[idx]
        body = _inertial(LINK_MASS[idx], (2 * radius, 2 * radius, max(0.05, float(np.linalg.norm(nxt)))),
                         np.asarray(nxt, float) / 2)
        body += _segment(nxt, radius)
        out += _link(p + j["child"], body)
        out += _joint(j["name"], "revolute", p + j["parent"], p + j["child"], j["xyz"], j["rpy"],
                      axis=j["axis"], limit=(j["lower"], j["upper"], ARM_EFFORT, vel, 0.5))
    # tool point (fingertip centre) and gripper
    tool = geometry["tool"]
    last = p + joints[-1]["child"]
    out += _link(p + "arm_tool_link")
    out += _joint(prefix + "_arm_tool_joint", "fixed", last, p + "arm_tool_link", tool["xyz"], tool["rpy"])
    tool_z = float(tool["xyz"][2])
    palm_z = tool_z - FINGER_SIZE[2]
    out += _link(p + "gripper_palm_link", _inertial(0.2, PALM_SIZE, (0, 0, palm_z - PALM_SIZE[2] / 2))
                 + _box(PALM_SIZE, (0, 0, palm_z - PALM_SIZE[2] / 2), material="dark"))
    out += _joint(prefix + "_gripper_palm_joint", "fixed", last, p + "gripper_palm_link")
    travel = geometry["gripper"]["travel"]
    for side, sign in (("l", 1.0), ("r", -1.0)):
        name = "gripper_finger_joint_" + side
        link = p + "gripper_finger_link_" + side
        # finger frame: at the palm face on the tool axis; q = distance of the inner face from the axis
        centre = (0.0, sign * FINGER_SIZE[1] / 2, FINGER_SIZE[2] / 2)
        out += _link(link, _inertial(FINGER_MASS, FINGER_SIZE, centre)
                     + _box(FINGER_SIZE, centre, material="alu"))
        out += _joint(name, "prismatic", last, link, (0, 0, palm_z), (0, 0, 0), axis=(0, sign, 0),
                      limit=(travel[0], travel[1], FINGER_EFFORT, FINGER_VELOCITY, 0.0))
    if camera:
        xyz, rpy = eye_mount(geometry)
        out += _link(p + "eye_link", _box((0.035, 0.18, 0.025), (0, 0, -0.02), material="dark",
                                          collision=False))
        out += _joint(prefix + "_eye_joint", "fixed", last, p + "eye_link", xyz, rpy)
        out += _link(p + "eye_rgb_optical_frame")
        out += _joint(prefix + "_eye_optical_joint", "fixed", p + "eye_link", p + "eye_rgb_optical_frame")
    return out


def base_urdf(prefix):
    p = prefix + "/"
    out = _link(p + "base_footprint", root=True)
    lx, ly, top = BASE_SIZE
    h = top - CHASSIS_CLEARANCE
    out += _link(p + "base_link", _inertial(20.0, (lx, ly, h), (0, 0, 0))
                 + _box((lx, ly, h), material="grey")
                 + _box(PLATE_SIZE, (0, 0, top + PLATE_SIZE[2] / 2 - (CHASSIS_CLEARANCE + h / 2)),
                        material="alu"))
    out += _joint(prefix + "_base_footprint_joint", "fixed", p + "base_footprint", p + "base_link",
                  (0, 0, CHASSIS_CLEARANCE + h / 2))
    for name, sx, sy in (("fl", 1, 1), ("fr", 1, -1), ("bl", -1, 1), ("br", -1, -1)):
        link = p + "wheel_link_" + name
        out += _link(link, _cylinder(WHEEL_RADIUS, 0.05, rpy=(math.pi / 2, 0, 0), material="dark",
                                     collision=False))
        out += _joint(prefix + "_wheel_mount_" + name, "fixed", p + "base_footprint", link,
                      (sx * WHEEL_BASE_X / 2, sy * WHEEL_BASE_Y / 2, WHEEL_RADIUS))
    out += _link(p + "laser_link", _cylinder(0.025, 0.07, material="dark", collision=False))
    out += _joint(prefix + "_laser_joint", "fixed", p + "base_footprint", p + "laser_link", LASER_XYZ)
    return out


def robot_urdf(robot, geometry=None, root_inertia=False):
    """The whole URDF text for 'rose' (base + arm + eye camera) or 'dummy' (arm only).
    root_inertia=True gives the root link a tiny inertial (for pybullet, which otherwise warns
    and assumes 1 kg; robot_state_publisher's KDL wants none)."""
    geometry = geometry or load_geometry()
    if robot == "rose":
        body = base_urdf("rose") + arm_urdf("rose", geometry, "rose/base_footprint",
                                             (ARM_MOUNT_X, 0, PLATE_TOP), camera=True)
    elif robot == "dummy":
        body = arm_urdf("dummy", geometry)
    else:
        raise ValueError("unknown robot %r (expected 'rose' or 'dummy')" % robot)
    if root_inertia:
        root = {"rose": "rose/base_footprint", "dummy": "dummy/arm_link_0"}[robot]
        tag = '<link name="%s">\n' % root
        body = body.replace(tag, tag + _inertial(0.001, (0.01, 0.01, 0.01)), 1)
    return ('<?xml version="1.0"?>\n<!-- generated by youbot_lab_description.urdf from %s; do not edit -->\n'
            '<robot name="%s">\n%s%s</robot>\n' % (geometry.get("_source", "youbot_arm.yaml"), robot,
                                                   MATERIALS, body))


def arm_joint_names(geometry=None):
    geometry = geometry or load_geometry()
    return [j["name"] for j in geometry["joints"]]


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1 or argv[0] not in ("rose", "dummy"):
        sys.stderr.write("usage: python3 -m youbot_lab_description.urdf rose|dummy\n")
        return 2
    sys.stdout.write(robot_urdf(argv[0]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
