"""The pybullet lab (no ROS): room, walls with window recesses, Dummy's table, both youBots, the
object and distractors, built from config/lab.yaml; each robot's arm and gripper is a
:class:`lab_sim.arm.Arm`, Rose's kinematic base steps with lab_sim.base's noise model. A mounted
arm never collides with its mount. The bridge (lab_sim.bridge) owns one World and steps it; sensors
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
# in lab_sim.arm's grasp assist - stays pybullet's: the simulator's business, no copy.
from ros_helpers.transforms import rpy_to_matrix, transform_matrix, yaw_quat

from lab_sim import base as base_model
from lab_sim.arm import Arm
from youbot_lab_description import urdf as urdf_gen

ROBOTS = ("dummy", "rose")
# A mounted arm never collides with its mount (SPEC §10): arm_link_0 stands on the mounting surface
# and arm_link_1 turns on it (its tilted collision cylinder reaches ~12 mm below the surface), so
# their pairs with the mount are disabled; the links above them still hit the mount like any body.
MOUNT_LINKS = ("arm_link_0", "arm_link_1")
MOUNTS = {"dummy": "table"}   # Rose's arm is part of Rose's own body (no self-collision in pybullet)
# Random streams of the lab's set-up, numpy.random.default_rng([seed, stream]): apart from the
# noise stream, so that a placement draw does not shift the base noise of the same seed.
# Dummy is bolted to its table (its mount is measured once, SPEC §2 "placed in a lab description
# file") and gets no placement error; Rose is put down by hand at every start.
PLACEMENT_STREAM = 0x524F53   # Rose's start placement
HAND_STREAM = 0x48414E        # place_object_by_hand


def default_config_path():
    """lab_sim's config/lab.yaml in the package's share directory (source, devel or install)."""
    return os.path.join(rospkg.RosPack().get_path("lab_sim"), "config", "lab.yaml")


def load_config(path=None):
    with open(path or default_config_path()) as f:
        return yaml.safe_load(f)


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
        nominal = [float(r["xyz"][0]), float(r["xyz"][1]), float(r["yaw"])]
        err = self.placement_error(cfg["robots"]["rose"].get("placement_error"),
                                   np.random.default_rng([self.seed, PLACEMENT_STREAM]))
        self._rose_true = [nominal[0] + err[0], nominal[1] + err[1], nominal[2] + err[2]]
        self._apply_rose_pose()
        self.hand_rng = np.random.default_rng([self.seed, HAND_STREAM])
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

    def placement_error(self, spec, rng):
        """(dx, dy, dyaw) of a placement by hand: N(0, xy_sigma) m per axis, N(0, yaw_sigma_deg);
        zeros with noise off or no ``spec`` ({xy_sigma, yaw_sigma_deg})."""
        if not self.noise_enabled or not spec:
            return 0.0, 0.0, 0.0
        unknown = set(spec) - {"xy_sigma", "yaw_sigma_deg"}
        if unknown:
            raise ValueError("placement error: unknown keys %s (known: xy_sigma, yaw_sigma_deg)" % sorted(unknown))
        sxy, syaw = float(spec.get("xy_sigma", 0.0)), math.radians(float(spec.get("yaw_sigma_deg", 0.0)))
        if not (sxy >= 0.0 and syaw >= 0.0):
            raise ValueError("placement error: sigmas must be >= 0, got %r" % (spec,))
        e = rng.standard_normal(3)
        return float(e[0] * sxy), float(e[1] * sxy), float(e[2] * syaw)

    def place_object_by_hand(self, x, y, yaw=0.0):
        """A person puts the object on the mark (x, y, yaw): place_object with the seeded error of
        lab.yaml's object.hand_placement_error (noise on). The message names the mark only - the
        person does not know where the object really lies."""
        vals = (x, y, yaw)
        if not all(math.isfinite(float(v)) for v in vals):
            return False, "place_object_by_hand: non-finite value in %r" % (vals,)
        dx, dy, dyaw = self.placement_error(self.config["object"].get("hand_placement_error"), self.hand_rng)
        ok, text = self.place_object(float(x) + dx, float(y) + dy, float(yaw) + dyaw)
        if not ok:
            return ok, text
        return True, "object put by hand on the mark (%.3f, %.3f, yaw %.3f)" % (x, y, yaw)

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
