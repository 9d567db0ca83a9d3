"""The pybullet lab (no ROS): room, walls with window recesses, Dummy's table, both youBots, the
object and distractors, built from config/lab.yaml; arm/gripper joint control with hard joint
stops, the contact-gated grasp assist (both fingers stalled on opposite side faces), faults for
tests (a stuck joint), and Rose's kinematic base with its noise model. A mounted arm never
collides with its mount. The bridge (lab_sim.bridge) owns one World and steps it; sensors
(lab_sim.sensors) read poses from it.

Contract used by the sensors: attributes ``client``, ``config``, ``sim_time``; ``body(name)``,
``link(body_name, link_name)``, ``link_pose(body_name, link_name)`` (4x4 numpy in map).
"""
import math
import os
import shutil
import tempfile

import numpy as np
import pybullet as pb
import rospkg
import yaml

# Poses leave the physics as 4x4 matrices and yaws enter it as quaternions through ros_helpers.transforms
# (the workspace's one quaternion/matrix helper); pybullet's own pose algebra on its (position,
# quaternion) pairs - invertTransform, multiplyTransforms, getMatrixFromQuaternion of a link state
# in the grasp assist's per-step check - stays pybullet's: the simulator's business, no copy.
from ros_helpers.transforms import rpy_to_matrix, transform_matrix, yaw_quat

from lab_sim import base as base_model
from youbot_lab_description import urdf as urdf_gen

ROBOTS = ("dummy", "rose")
FINGERS = ("gripper_finger_joint_l", "gripper_finger_joint_r")
# A mounted arm never collides with its mount (SPEC §10): arm_link_0 stands on the mounting surface
# and arm_link_1 turns on it (its tilted collision cylinder reaches ~12 mm below the surface), so
# their pairs with the mount are disabled; the links above them still hit the mount like any body.
MOUNT_LINKS = ("arm_link_0", "arm_link_1")
MOUNTS = {"dummy": "table"}   # Rose's arm is part of Rose's own body (no self-collision in pybullet)
LIMIT_SLACK = 1e-6            # rad or m a joint may sit beyond a limit before the sim puts it back


def default_config_path():
    """lab_sim's config/lab.yaml in the package's share directory (source, devel or install)."""
    return os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "lab.yaml")


def load_config(path=None):
    with open(path or default_config_path()) as f:
        return yaml.safe_load(f)




class Arm:
    """Joint control of one youBot arm + gripper in pybullet. Setpoints move towards the target at
    <= the joint velocity limit (the driver's joint controllers), position motors follow them."""

    def __init__(self, world, robot, body, geometry, cfg):
        self.world, self.robot, self.body = world, robot, body
        self.client = world.client
        self.names = [j["name"] for j in geometry["joints"]]
        self.limits = {j["name"]: (float(j["lower"]), float(j["upper"])) for j in geometry["joints"]}
        travel = geometry["gripper"]["travel"]
        for f in FINGERS:
            self.limits[f] = (float(travel[0]), float(travel[1]))
        self.vmax = float(geometry["velocity_limit"])
        self.index = {}
        for i in range(pb.getNumJoints(body, physicsClientId=self.client)):
            info = pb.getJointInfo(body, i, physicsClientId=self.client)
            self.index[info[1].decode()] = i
        self.jidx = [self.index[n] for n in self.names]
        self.fidx = [self.index[f] for f in FINGERS]
        self.palm = self.index[self.names[-1]]  # arm_link_5 (child link of arm_joint_5)
        acfg, gcfg = cfg.get("arm", {}), cfg.get("gripper", {})
        self.force = float(acfg.get("holding_force", 30.0))
        self.kp = float(acfg.get("position_gain", 0.3))
        self.off_friction = float(acfg.get("off_friction", 0.05))
        self.finger_force = float(gcfg.get("finger_force", 10.0))
        self.finger_speed = float(gcfg.get("finger_speed", 0.02))
        self.assist = bool(gcfg.get("assist", True))
        self.assist_force = float(gcfg.get("assist_max_force", 20.0))
        self.side_cos = math.cos(math.radians(float(gcfg.get("assist_side_deg", 25.0))))
        self.assist_min_force = float(gcfg.get("assist_min_force", 0.5))
        self.assist_stall_s = float(gcfg.get("assist_stall_s", 0.05))
        self._grip_steps = 0
        self.finger_friction = float(gcfg.get("friction", 1.0))
        for i in self.fidx:
            pb.changeDynamics(body, i, lateralFriction=self.finger_friction, physicsClientId=self.client)
        self.motors_on = True
        self.setpoint = np.zeros(5)
        self.target = np.zeros(5)
        self.velocity = np.zeros(5)
        self.mode = ["position"] * 5
        self.finger_target = np.zeros(2)
        self.constraint = None
        self._no_contact_steps = 0
        self.stuck = {}     # name -> position: joints that follow no command (fault injection)

    # -- state -------------------------------------------------------------------------------
    def reset(self, q, fingers=(0.0, 0.0)):
        self.release()
        q = np.asarray(q, float)
        for k, i in enumerate(self.jidx):
            pb.resetJointState(self.body, i, q[k], 0.0, physicsClientId=self.client)
        for k, i in enumerate(self.fidx):
            pb.resetJointState(self.body, i, fingers[k], 0.0, physicsClientId=self.client)
        self.setpoint, self.target = q.copy(), q.copy()
        self.velocity = np.zeros(5)
        self.mode = ["position"] * 5
        self.finger_target = np.asarray(fingers, float)
        self.motors_on = True
        self.stuck = {}

    def enforce_limits(self):
        """Hard stops: a joint pushed beyond its limits (by contacts, external forces) is put back
        onto the limit with zero velocity - pybullet's soft joint limits alone let a finger run
        away under large contact forces."""
        c = self.client
        idx = self.jidx + self.fidx
        names = self.names + list(FINGERS)
        for k, s in enumerate(pb.getJointStates(self.body, idx, physicsClientId=c)):
            lo, hi = self.limits[names[k]]
            if s[0] < lo - LIMIT_SLACK or s[0] > hi + LIMIT_SLACK:
                pb.resetJointState(self.body, idx[k], min(hi, max(lo, s[0])), 0.0, physicsClientId=c)

    def joint_positions(self):
        states = pb.getJointStates(self.body, self.jidx + self.fidx, physicsClientId=self.client)
        return [s[0] for s in states], [s[1] for s in states], [s[3] for s in states]

    # -- commands (already checked by lab_sim.commands) ------------------------------------
    def command_positions(self, values):
        """Joint/finger setpoints {name: value}. Like the real driver, an arm position command
        drives the joints again after switchOffMotors (setData switches the controller mode)."""
        if any(name not in FINGERS for name in values):
            self.set_motors(True)
        for name, v in values.items():
            if name in FINGERS:
                self.finger_target[FINGERS.index(name)] = v
            else:
                k = self.names.index(name)
                self.mode[k] = "position"
                self.target[k] = v

    def command_velocities(self, values):
        if values:
            self.set_motors(True)
        for name, v in values.items():
            k = self.names.index(name)
            self.mode[k] = "velocity"
            self.velocity[k] = v

    def set_motors(self, on):
        """Off: the joints are released (current 0: the arm sags). On: hold where the arm is."""
        if on and not self.motors_on:
            q, _, _ = self.joint_positions()
            self.setpoint = np.asarray(q[:5], float)
            self.target = self.setpoint.copy()
            self.mode = ["position"] * 5
        self.motors_on = bool(on)

    # -- faults (lab_sim/inject_fault, for tests) --------------------------------------------
    def stick(self, name):
        """Joint or finger `name` stops where it is and follows no command until clear_faults()."""
        if name not in self.limits:
            raise KeyError("no joint %r (have %s)" % (name, ", ".join(self.names + list(FINGERS))))
        q, _, _ = self.joint_positions()
        self.stuck[name] = float(q[(self.names + list(FINGERS)).index(name)])

    def clear_faults(self):
        self.stuck = {}

    # -- per physics step --------------------------------------------------------------------
    def step(self, dt):
        c = self.client
        if self.motors_on:
            vel = [0.0] * 5
            step = self.vmax * dt
            sp = self.setpoint
            for k in range(5):
                lo, hi = self.limits[self.names[k]]
                s = float(sp[k])
                if self.names[k] in self.stuck:
                    d = self.stuck[self.names[k]] - s
                elif self.mode[k] == "position":
                    d = min(step, max(-step, float(self.target[k]) - s))
                else:
                    d = float(self.velocity[k]) * dt
                new = min(hi, max(lo, s + d))
                vel[k] = (new - s) / dt
                sp[k] = new
            pb.setJointMotorControlArray(self.body, self.jidx, pb.POSITION_CONTROL,
                                         targetPositions=sp.tolist(), targetVelocities=vel,
                                         forces=[self.force] * 5, positionGains=[self.kp] * 5,
                                         velocityGains=[1.0] * 5, physicsClientId=c)
        else:
            pb.setJointMotorControlArray(self.body, self.jidx, pb.VELOCITY_CONTROL,
                                         targetVelocities=[0.0] * 5, forces=[self.off_friction] * 5,
                                         physicsClientId=c)
        for k, i in enumerate(self.fidx):
            pb.setJointMotorControl2(self.body, i, pb.POSITION_CONTROL,
                                     targetPosition=float(self.stuck.get(FINGERS[k], self.finger_target[k])),
                                     maxVelocity=self.finger_speed, force=self.finger_force,
                                     positionGain=0.5, physicsClientId=c)

    # -- grasp assist ------------------------------------------------------------------------
    def finger_contacts(self, obj):
        c = self.client
        return [len(pb.getContactPoints(self.body, obj, i, -1, physicsClientId=c)) > 0 for i in self.fidx]

    def opening(self):
        pos = [s[0] for s in pb.getJointStates(self.body, self.fidx, physicsClientId=self.client)]
        return any(self.finger_target[k] > pos[k] + 0.0005 for k in range(2))

    def side_grip(self, obj):
        """True when both fingers press on opposite side faces of the object: each finger's
        (force-weighted) contact normal lies within ``assist_side_deg`` of the finger's own
        travel axis and of one of the object's side-face normals (±x, ±y of the object, never
        its top or bottom), so a fingertip on the top face or on an edge does not count."""
        c = self.client
        _, oq = pb.getBasePositionAndOrientation(obj, physicsClientId=c)
        rot_obj = np.array(pb.getMatrixFromQuaternion(oq)).reshape(3, 3)
        ls = pb.getLinkState(self.body, self.palm, computeForwardKinematics=True, physicsClientId=c)
        travel = np.array(pb.getMatrixFromQuaternion(ls[1])).reshape(3, 3)[:, 1]   # tool y: l opens along +y
        for k, i in enumerate(self.fidx):
            pts = pb.getContactPoints(self.body, obj, i, -1, physicsClientId=c)
            force = sum(p[9] for p in pts)
            if force < self.assist_min_force:
                return False
            n = sum(p[9] * np.asarray(p[7]) for p in pts)       # on the object, towards the finger
            n = n / max(np.linalg.norm(n), 1e-12)
            if float(n @ travel) * (1.0 if k == 0 else -1.0) < self.side_cos:
                return False
            local = rot_obj.T @ n
            if abs(local[2]) > math.sqrt(1.0 - self.side_cos ** 2) or max(abs(local[0]), abs(local[1])) < self.side_cos:
                return False
        return True

    def stalled_closing(self):
        """Both fingers held short of a closing target and (nearly) still: stalled on something."""
        states = pb.getJointStates(self.body, self.fidx, physicsClientId=self.client)
        return all(self.finger_target[k] < s[0] - 0.0003 and abs(s[1]) < 0.1 * self.finger_speed
                   for k, s in enumerate(states))

    def update_assist(self, obj):
        """The contact-gated grasp assist: a fixed constraint palm→object engages only once both
        fingers are stalled on opposite side faces of the object (``side_grip``,
        ``stalled_closing``) for ``assist_stall_s``; without it friction alone holds (a fingertip
        on top or an edge lifts nothing, a jerk can shake the object loose). It is released as
        soon as a finger opens or a finger has lost contact for 0.1 s."""
        if not self.assist:
            return
        if self.constraint is None and not pb.getContactPoints(self.body, obj, physicsClientId=self.client):
            self._grip_steps = 0
            return  # cheap early out: the robot does not touch the object at all
        both = all(self.finger_contacts(obj))
        if self.constraint is None:
            gripping = both and not self.opening() and self.stalled_closing() and self.side_grip(obj)
            self._grip_steps = self._grip_steps + 1 if gripping else 0
            if self._grip_steps * self.world.dt >= self.assist_stall_s:
                c = self.client
                ls = pb.getLinkState(self.body, self.palm, computeForwardKinematics=True, physicsClientId=c)
                op, oq = pb.getBasePositionAndOrientation(obj, physicsClientId=c)
                inv_p, inv_q = pb.invertTransform(ls[0], ls[1])
                rel_p, rel_q = pb.multiplyTransforms(inv_p, inv_q, op, oq)
                self.constraint = pb.createConstraint(self.body, self.palm, obj, -1, pb.JOINT_FIXED,
                                                      [0, 0, 0], rel_p, [0, 0, 0], rel_q, [0, 0, 0, 1],
                                                      physicsClientId=c)
                pb.changeConstraint(self.constraint, maxForce=self.assist_force, physicsClientId=c)
                self._no_contact_steps = 0
            return
        if self.opening():
            self.release()
            return
        self._no_contact_steps = 0 if both else self._no_contact_steps + 1
        if self._no_contact_steps > 25:
            self.release()

    def release(self):
        self._grip_steps = 0
        if self.constraint is not None:
            pb.removeConstraint(self.constraint, physicsClientId=self.client)
            self.constraint = None


class World:
    """The whole lab. ``seed`` seeds noise and random spawns; ``noise`` overrides
    config['noise']['enabled']; ``gui`` opens the pybullet GUI instead of DIRECT; ``object_xy``
    overrides the object's spawn position and ``object_yaw`` (rad) its spawn yaw; ``on_connect(client)`` runs right after connecting."""

    def __init__(self, config=None, seed=0, noise=None, gui=False, object_xy=None, geometry=None,
                 on_connect=None, object_yaw=None):
        if config is None or isinstance(config, str):
            config = load_config(config)
        self.config = config
        self.geometry = geometry or urdf_gen.load_geometry()
        self.noise_enabled = bool(config.get("noise", {}).get("enabled", True) if noise is None else noise)
        self.object_xy_override = object_xy
        self.object_yaw_override = None if object_yaw is None else float(object_yaw)
        self.client = pb.connect(pb.GUI if gui else pb.DIRECT)
        if on_connect is not None:  # e.g. load a renderer plugin before any body exists
            on_connect(self.client)
        self.dt = float(config.get("physics", {}).get("time_step", 0.004))
        self.sim_time = 0.0
        self.bodies = {}
        self._link_index = {}
        self._tmp = tempfile.mkdtemp(prefix="lab_sim_")
        self.events = []  # (robot, text) reports for the bridge (base contacts etc.)
        self.rng = np.random.default_rng(seed)
        self.seed = seed
        self._build()
        self.base_noise = base_model.BaseNoise(config.get("noise", {}).get("base", {}), self.rng,
                                               self.noise_enabled)
        self.odom = base_model.Odometry()
        self.base_cmd = (0.0, 0.0, 0.0)
        self.reset(seed)

    # -- construction ------------------------------------------------------------------------
    def _box(self, name, half, pos, yaw=0.0, mass=0.0, rgba=(0.8, 0.8, 0.8, 1), friction=0.8):
        c = self.client
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, rgbaColor=rgba, physicsClientId=c)
        b = pb.createMultiBody(mass, col, vis, pos, yaw_quat(yaw), physicsClientId=c)
        pb.changeDynamics(b, -1, lateralFriction=friction, physicsClientId=c)
        self.bodies[name] = b
        return b

    def _walls(self):
        """One static body of boxes: east (x=0), north (y=0, with recesses), west, south walls."""
        room = self.config["room"]
        lx, ly = room["size"]
        h, t = float(room["wall_height"]), float(room["wall_thickness"])
        boxes = []  # (half extents, centre)

        def add(x0, x1, y0, y1, z0, z1):
            if x1 - x0 > 1e-6 and y1 - y0 > 1e-6 and z1 - z0 > 1e-6:
                boxes.append(([(x1 - x0) / 2, (y1 - y0) / 2, (z1 - z0) / 2],
                              [(x0 + x1) / 2, (y0 + y1) / 2, (z0 + z1) / 2]))
        recesses = room.get("recesses", [])
        depth = max([float(r["depth"]) for r in recesses] + [0.0])
        # north wall: a back layer behind the niches, a front layer (depth thick) with the niches cut out
        add(-t, lx + t, -t - depth, -depth, 0, h)
        xs = sorted(recesses, key=lambda r: r["x"][0])
        x = -t
        for r in xs:
            add(x, r["x"][0], -depth, 0, 0, h)
            add(r["x"][0], r["x"][1], -depth, 0, 0, r["z"][0])
            add(r["x"][0], r["x"][1], -depth, 0, r["z"][1], h)
            # a deeper niche than `depth` is not modelled; a shallower one gets a filler
            d = float(r["depth"])
            add(r["x"][0], r["x"][1], -depth, -d, r["z"][0], r["z"][1])
            x = r["x"][1]
        add(x, lx + t, -depth, 0, 0, h)
        add(-t, 0, 0, ly + t, 0, h)            # east wall, x = 0
        add(lx, lx + t, 0, ly + t, 0, h)       # west wall
        add(0, lx, ly, ly + t, 0, h)           # south wall
        c = self.client
        rgba = room.get("wall_rgba", [0.85, 0.85, 0.82, 1])
        col = pb.createCollisionShapeArray([pb.GEOM_BOX] * len(boxes), halfExtents=[b[0] for b in boxes],
                                           collisionFramePositions=[b[1] for b in boxes], physicsClientId=c)
        vis = pb.createVisualShapeArray([pb.GEOM_BOX] * len(boxes), halfExtents=[b[0] for b in boxes],
                                        visualFramePositions=[b[1] for b in boxes],
                                        rgbaColors=[rgba] * len(boxes), physicsClientId=c)
        self.bodies["walls"] = pb.createMultiBody(0, col, vis, [0, 0, 0], physicsClientId=c)
        self.wall_boxes = boxes

    def _build(self):
        c, cfg = self.client, self.config
        phys = cfg.get("physics", {})
        pb.setGravity(0, 0, float(phys.get("gravity", -9.81)), physicsClientId=c)
        pb.setTimeStep(self.dt, physicsClientId=c)
        pb.setPhysicsEngineParameter(numSolverIterations=int(phys.get("solver_iterations", 50)),
                                     physicsClientId=c)
        room = cfg["room"]
        lx, ly = room["size"]
        floor_col = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        # a 5 cm thick visual slab with its top at z = 0: a thin one z-fights in EGL's 16-bit depth
        # buffer and renders the floor ~1.5 mm low
        floor_vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[lx / 2 + 0.2, ly / 2 + 0.2, 0.025],
                                         visualFramePosition=[lx / 2, ly / 2, -0.025],
                                         rgbaColor=room.get("floor_rgba", [0.45, 0.45, 0.47, 1]),
                                         physicsClientId=c)
        self.bodies["floor"] = pb.createMultiBody(0, floor_col, floor_vis, [0, 0, 0], physicsClientId=c)
        pb.changeDynamics(self.bodies["floor"], -1, lateralFriction=float(room.get("friction", 0.8)),
                          physicsClientId=c)
        self._walls()
        tb = cfg["table"]
        th = float(tb["height"])
        self._box("table", [tb["size"][0] / 2, tb["size"][1] / 2, th / 2],
                  [tb["center"][0], tb["center"][1], th / 2], rgba=tb.get("rgba", [0.55, 0.4, 0.25, 1]))
        # robots
        self.arms = {}
        for robot in ROBOTS:
            path = os.path.join(self._tmp, robot + ".urdf")
            with open(path, "w") as f:
                f.write(urdf_gen.robot_urdf(robot, self.geometry, root_inertia=True))
            body = pb.loadURDF(path, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE,
                               physicsClientId=c)
            self.bodies[robot] = body
            self.arms[robot] = Arm(self, robot, body, self.geometry, cfg)
        for robot, mount in MOUNTS.items():
            for link in MOUNT_LINKS:
                pb.setCollisionFilterPair(self.bodies[robot], self.bodies[mount], self.link(robot, link), -1, 0,
                                          physicsClientId=c)
        # object and distractors
        ob = cfg["object"]
        half = [s / 2 for s in ob["size"]]
        self._box("object", half, [1, 1, half[2]], mass=float(ob["mass"]), rgba=ob["rgba"],
                  friction=float(ob.get("friction", 0.9)))
        pb.changeDynamics(self.bodies["object"], -1, spinningFriction=0.001, rollingFriction=0.0001,
                          physicsClientId=c)
        self.distractors = []
        for d in cfg.get("distractors", []):
            self._box(d["name"], [s / 2 for s in d["size"]], [d["xy"][0], d["xy"][1], d["size"][2] / 2],
                      yaw=float(d.get("yaw", 0.0)), mass=float(d.get("mass", 0.05)), rgba=d["rgba"])
            self.distractors.append(d["name"])

    # -- contract for sensors ----------------------------------------------------------------
    def body(self, name):
        if name not in self.bodies:
            raise KeyError("no body %r (have %s)" % (name, ", ".join(sorted(self.bodies))))
        return self.bodies[name]

    def link(self, body_name, link_name):
        """pybullet link index of a link ('arm_link_0' or 'rose/arm_link_0'); -1 for the root."""
        key = (body_name, link_name)
        if key in self._link_index:
            return self._link_index[key]
        b = self.body(body_name)
        c = self.client
        short = link_name.split("/")[-1]
        root = pb.getBodyInfo(b, physicsClientId=c)[0].decode().split("/")[-1]
        if short == root:
            idx = -1
        else:
            idx = None
            for i in range(pb.getNumJoints(b, physicsClientId=c)):
                if pb.getJointInfo(b, i, physicsClientId=c)[12].decode().split("/")[-1] == short:
                    idx = i
                    break
            if idx is None:
                raise KeyError("body %r has no link %r" % (body_name, link_name))
        self._link_index[key] = idx
        return idx

    def link_pose(self, body_name, link_name):
        """4x4 pose of a link's URDF frame in map. Body 'hawk' has the wall camera's optical frame."""
        if body_name == "hawk":
            return self.camera_pose("hawk")
        b = self.body(body_name)
        idx = self.link(body_name, link_name)
        c = self.client
        if idx == -1:
            return self._root_pose(b)
        ls = pb.getLinkState(b, idx, computeForwardKinematics=True, physicsClientId=c)
        return transform_matrix(ls[4], ls[5])

    def camera_pose(self, name):
        cam = self.config["cameras"][name]
        r, p, y = cam["rpy"]
        t = np.eye(4)
        t[:3, :3] = rpy_to_matrix((r, p, y))
        t[:3, 3] = cam["xyz"]
        return t

    def _root_pose(self, b):
        c = self.client
        pos, quat = pb.getBasePositionAndOrientation(b, physicsClientId=c)
        dyn = pb.getDynamicsInfo(b, -1, physicsClientId=c)
        inv_p, inv_q = pb.invertTransform(dyn[3], dyn[4])
        p2, q2 = pb.multiplyTransforms(pos, quat, inv_p, inv_q)
        return transform_matrix(p2, q2)

    def _set_root_pose(self, b, pos, quat):
        c = self.client
        dyn = pb.getDynamicsInfo(b, -1, physicsClientId=c)
        p2, q2 = pb.multiplyTransforms(pos, quat, dyn[3], dyn[4])
        pb.resetBasePositionAndOrientation(b, p2, q2, physicsClientId=c)

    # -- poses -------------------------------------------------------------------------------
    def rose_pose(self):
        """True (x, y, yaw) of rose/base_footprint in map."""
        return tuple(self._rose_true)

    def dummy_base_pose(self):
        return self._root_pose(self.bodies["dummy"])

    def object_pose(self):
        pos, quat = pb.getBasePositionAndOrientation(self.bodies["object"], physicsClientId=self.client)
        return pos, quat

    def _named_joints(self, spec):
        if isinstance(spec, str):
            return list(self.geometry[spec])
        return [float(v) for v in spec]

    # -- reset / place -----------------------------------------------------------------------
    def reset(self, seed=None):
        if seed is not None:
            self.seed = int(seed)
            self.rng = np.random.default_rng(self.seed)
        cfg = self.config
        d = cfg["robots"]["dummy"]["arm_base"]
        self._set_root_pose(self.bodies["dummy"], d["xyz"], yaw_quat(float(d["yaw"])))
        r = cfg["robots"]["rose"]["base"]
        self._rose_true = [float(r["xyz"][0]), float(r["xyz"][1]), float(r["yaw"])]
        self._apply_rose_pose()
        for robot in ROBOTS:
            self.arms[robot].reset(self._named_joints(cfg["robots"][robot].get("start_joints", "fold")))
        self.base_cmd = (0.0, 0.0, 0.0)
        self.odom.reset()
        if hasattr(self, "base_noise"):
            self.base_noise.reset(self.rng)
        ob = cfg["object"]
        spawn = ob.get("spawn", {})
        if self.object_xy_override is not None:
            x, y = self.object_xy_override
            yaw = float(spawn.get("yaw", 0.0))
        elif spawn.get("mode", "fixed") == "random":
            reg = spawn["region"]
            x = float(self.rng.uniform(*reg["x"]))
            y = float(self.rng.uniform(*reg["y"]))
            yaw = float(self.rng.uniform(-math.pi, math.pi))
        else:
            x, y = spawn["xy"]
            yaw = float(spawn.get("yaw", 0.0))
        if self.object_yaw_override is not None:
            yaw = self.object_yaw_override
        self.place_object(x, y, yaw)
        for dd in cfg.get("distractors", []):
            b = self.bodies[dd["name"]]
            pb.resetBasePositionAndOrientation(b, [dd["xy"][0], dd["xy"][1], dd["size"][2] / 2],
                                               yaw_quat(float(dd.get("yaw", 0.0))), physicsClientId=self.client)
            pb.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        self.events = []
        return True, "lab reset with seed %d" % self.seed

    def place_object(self, x, y, yaw=0.0):
        """Put the object on the floor at (x, y, yaw) in map. Returns (success, message)."""
        vals = (x, y, yaw)
        if not all(math.isfinite(float(v)) for v in vals):
            return False, "place_object: non-finite value in %r" % (vals,)
        lx, ly = self.config["room"]["size"]
        size = self.config["object"]["size"]
        margin = 0.5 * math.hypot(size[0], size[1])
        if not (margin <= x <= lx - margin and margin <= y <= ly - margin):
            return False, ("place_object: (%.3f, %.3f) is outside the room floor [%.2f, %.2f] x [%.2f, %.2f]"
                           % (x, y, margin, lx - margin, margin, ly - margin))
        tb = self.config["table"]
        if (abs(x - tb["center"][0]) < tb["size"][0] / 2 + margin
                and abs(y - tb["center"][1]) < tb["size"][1] / 2 + margin):
            return False, "place_object: (%.3f, %.3f) is under or at the table" % (x, y)
        for arm in self.arms.values():
            arm.release()
        b = self.bodies["object"]
        pb.resetBasePositionAndOrientation(b, [x, y, size[2] / 2 + 0.0005], yaw_quat(yaw),
                                           physicsClientId=self.client)
        pb.resetBaseVelocity(b, [0, 0, 0], [0, 0, 0], physicsClientId=self.client)
        return True, "object placed at (%.3f, %.3f, yaw %.3f)" % (x, y, yaw)

    # -- base --------------------------------------------------------------------------------
    def set_base_command(self, twist):
        self.base_cmd = tuple(float(v) for v in twist)

    def _apply_rose_pose(self):
        x, y, yaw = self._rose_true
        self._set_root_pose(self.bodies["rose"], [x, y, 0.0], yaw_quat(yaw))

    def _base_contact(self):
        """Name of what Rose's chassis touches (walls, table, dummy), or None."""
        c = self.client
        rose = self.bodies["rose"]
        chassis = self.link("rose", "base_link")
        for name in ("walls", "table", "dummy"):
            pts = pb.getClosestPoints(rose, self.bodies[name], 0.0, linkIndexA=chassis, physicsClientId=c)
            if any(p[8] < 0.0 for p in pts):
                return name
        return None

    def _step_base(self, dt):
        cmd = self.base_cmd
        moving = any(abs(v) > 0 for v in cmd)
        was = self.base_noise._moving
        old = list(self._rose_true)
        if was and not moving:
            dx, dy = self.base_noise.stop_slide()
            x, y, yaw = self._rose_true
            self._rose_true = [x + math.cos(yaw) * dx - math.sin(yaw) * dy,
                               y + math.sin(yaw) * dx + math.cos(yaw) * dy, yaw]
        true = self.base_noise.true_twist(cmd, dt)
        if moving:
            self._rose_true = list(base_model.integrate_planar(self._rose_true, true, dt))
        if self._rose_true != old:
            self._apply_rose_pose()
            hit = self._base_contact()
            if hit:
                self._rose_true = old
                self._apply_rose_pose()
                self.base_cmd = (0.0, 0.0, 0.0)
                self.base_noise.true_twist(self.base_cmd, dt)
                self.odom.twist = (0.0, 0.0, 0.0)
                self.events.append(("rose", "base stopped: contact with %s at (%.3f, %.3f)"
                                    % (hit, old[0], old[1])))
                return
        self.odom.update(self.base_cmd, dt)

    # -- stepping ----------------------------------------------------------------------------
    def step(self, n=1):
        c = self.client
        obj = self.bodies["object"]
        for _ in range(n):
            self._step_base(self.dt)
            for arm in self.arms.values():
                arm.step(self.dt)
                arm.update_assist(obj)
            pb.stepSimulation(physicsClientId=c)
            for arm in self.arms.values():
                arm.enforce_limits()
            self.sim_time += self.dt

    def holding(self, robot):
        """True while both fingers of the robot's gripper touch the object."""
        return all(self.arms[robot].finger_contacts(self.bodies["object"]))

    def close(self):
        try:
            pb.disconnect(self.client)
        except pb.error:
            pass
        shutil.rmtree(self._tmp, ignore_errors=True)
