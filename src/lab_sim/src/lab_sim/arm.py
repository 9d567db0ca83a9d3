"""One youBot arm and its gripper in the pybullet lab (no ROS): joint control as the driver's
joint controllers do it (setpoints move towards the target at <= the joint velocity limit,
position motors follow them; velocity commands; the driver's trajectory controllers
(lab_sim.trajectory); calibration; motors off: the joints are released and carry their drive
trains), hard joint stops, faults for tests (a stuck joint) and the contact-gated grasp assist
(both fingers stalled on opposite side faces). lab_sim.world builds the arms and steps them.
"""
import math

import numpy as np
import pybullet as pb

from lab_sim import trajectory as traj

FINGERS = ("gripper_finger_joint_l", "gripper_finger_joint_r")
LIMIT_SLACK = 1e-6            # rad or m a joint may sit beyond a limit before the sim puts it back
# youbot_driver YouBotManipulator::calibrateManipulator: each joint turns at 1 rpm (a motor speed of
# 1/gear ratio rounds per minute) towards its calibration end stop, where its encoder reads 0
CALIBRATION_SPEED = 2.0 * math.pi / 60.0      # rad/s
CALIBRATION_REACHED = 1e-3                    # rad from the stop: the joint stalls there (current up)
CALIBRATION_SETTLE_S = 0.1                    # s: "wait to let the joint stop the motion"


def drive_inertias(cfg, names):
    """[kg m^2] the drive train adds to each joint with the motors off: the motor's rotor inertia
    (lab.yaml arm.off_rotor_inertia) reflected through the joint's gear (driver.joints' gear_ratio,
    youbot-manipulator.cfg): J = rotor / ratio^2. 0 without a driver section."""
    rotor = float(cfg.get("arm", {}).get("off_rotor_inertia", 0.0))
    joints = (cfg.get("driver") or {}).get("joints", {})
    out = []
    for n in names:
        g = joints.get(n, {}).get("gear_ratio")
        if g is None or rotor <= 0.0:
            out.append(0.0)
            continue
        ratio = float(g[0]) / float(g[1]) if isinstance(g, (list, tuple)) else float(g)
        out.append(rotor / ratio ** 2)
    return out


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
        # with the motors off a joint is its link plus its passive drive train: the rotor's reflected
        # inertia about the joint axis, added to the child link's inertia while the motors are off
        # (with them on, the servo model - velocity-limited setpoints, holding_force - includes it)
        self._link_inertia = {}
        self._off_inertia = {}
        for i, extra in zip(self.jidx, drive_inertias(cfg, self.names)):
            diag = np.asarray(pb.getDynamicsInfo(body, i, physicsClientId=self.client)[2], float)
            axis = np.abs(np.asarray(pb.getJointInfo(body, i, physicsClientId=self.client)[13], float))
            self._link_inertia[i] = diag
            self._off_inertia[i] = diag + extra * axis ** 2
        drv = cfg.get("driver") or {}
        tc = drv.get("trajectory_controller", {})
        self._traj_gains = [dict(tc.get("default", {}), **tc.get(n, {})) for n in self.names]
        self._traj_cycle = float(drv.get("ethercat_cycle_s", traj.DEFAULT_CYCLE_S))
        self.controllers = self._new_controllers()
        self.calibrating = None   # None, or {"done": set of joint indices, "settle": s left}
        self.released = set()     # joint indices released (current 0) while the others hold
        self._deferred = []       # commands that came during calibration (upstream: queued, then applied)
        self._last_vel = [0.0] * 5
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
        self.stuck = {}
        self.controllers = self._new_controllers()
        self.calibrating = None
        self.released = set()
        self._deferred = []
        self.set_motors(True)

    def _new_controllers(self):
        return [traj.JointTrajectoryController(self.world.sim_time, g, self._traj_cycle) for g in self._traj_gains]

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
        if self.calibrating is not None:
            self._deferred.append((self.command_positions, values))
            return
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
        if self.calibrating is not None:
            self._deferred.append((self.command_velocities, values))
            return
        if values:
            self.set_motors(True)
        for name, v in values.items():
            k = self.names.index(name)
            self.mode[k] = "velocity"
            self.velocity[k] = v

    def set_motors(self, on):
        """Off: the joints are released (current 0: the arm sags, each joint carrying its drive
        train's inertia). On: hold where the arm is."""
        if on and (not self.motors_on or self.released):
            q, _, _ = self.joint_positions()
            self.setpoint = np.asarray(q[:5], float)
            self.target = self.setpoint.copy()
            self.mode = ["position"] * 5
            self.released = set()
        self.motors_on = bool(on)
        for i in self.jidx:
            diag = (self._link_inertia if on else self._off_inertia)[i]
            pb.changeDynamics(self.body, i, localInertiaDiagonal=diag.tolist(), physicsClientId=self.client)

    # -- the driver's trajectory controllers and calibration -------------------------------
    def follow_trajectory(self, points):
        """Per joint [(time_from_start s, position, velocity, acceleration)] from now (sim time),
        appended to what each joint's controller still runs (lab_sim.trajectory). Returns the
        joints whose controller refused its points (upstream: a warning, the goal still stands)."""
        now = self.world.sim_time
        refused = []
        for k, pts in enumerate(points):
            try:
                self.controllers[k].set_trajectory(now, pts, now)
            except ValueError as e:
                refused.append((self.names[k], str(e)))
        if any(c.active for c in self.controllers):
            self.set_motors(True)
        return refused

    def cancel_trajectory(self):
        now = self.world.sim_time
        for c in self.controllers:
            c.cancel(now)

    def trajectory_active(self):
        return any(c.active for c in self.controllers)

    def calibrate(self):
        """calibrateManipulator(true): every joint turns at CALIBRATION_SPEED towards its
        calibration end stop (the limit nearest the encoder's zero: the folded end), is released
        (current 0) on reaching it; done when all are (``calibrating`` is None again). lab_sim's
        joints have no encoder offset to find: the readings stay as they were."""
        self.set_motors(True)
        for c in self.controllers:
            c.active = False
        self.calibrating = {"done": set(), "settle": CALIBRATION_SETTLE_S}
        for k, n in enumerate(self.names):
            lo, hi = self.limits[n]
            self.mode[k] = "calibrate"
            self.target[k] = lo if abs(lo) <= abs(hi) else hi

    def _step_calibration(self, q, dt):
        cal = self.calibrating
        for k in range(5):
            if k not in cal["done"] and abs(q[k] - self.target[k]) < CALIBRATION_REACHED:
                cal["done"].add(k)
                self.released.add(k)
        if len(cal["done"]) == 5:
            cal["settle"] -= dt
            if cal["settle"] <= 0.0:
                self.calibrating = None
                self.mode = ["position"] * 5
                self.released = set()
                self.set_motors(False)     # every joint ends at current 0 on its stop
                deferred, self._deferred = self._deferred, []
                for fn, values in deferred:
                    fn(values)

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
    def _joint_step(self, k, s, dt):
        """The setpoint change of arm joint k (setpoint s) in one step: a stuck joint, an active
        trajectory controller (it overrides the joint's command, as in the driver's EtherCAT
        thread), calibration, a position target, a velocity."""
        name = self.names[k]
        if name in self.stuck:
            return self.stuck[name] - s
        ctrl = self.controllers[k]
        if ctrl.active:
            v = ctrl.update(self.world.sim_time, s, self._last_vel[k])
            if not ctrl.active:            # the trajectory ended: the driver leaves velocity 0
                self.mode[k], self.velocity[k] = "velocity", 0.0
            return 0.0 if v is None else min(self.vmax, max(-self.vmax, v)) * dt
        step = (CALIBRATION_SPEED if self.mode[k] == "calibrate" else self.vmax) * dt
        if self.mode[k] in ("position", "calibrate"):
            return min(step, max(-step, float(self.target[k]) - s))
        return float(self.velocity[k]) * dt

    def step(self, dt):
        c = self.client
        if self.motors_on:
            if self.calibrating is not None:
                q, _, _ = self.joint_positions()
                self._step_calibration(q, dt)
        if self.motors_on:
            vel = [0.0] * 5
            sp = self.setpoint
            for k in range(5):
                lo, hi = self.limits[self.names[k]]
                s = float(sp[k])
                new = min(hi, max(lo, s + self._joint_step(k, s, dt)))
                vel[k] = (new - s) / dt
                sp[k] = new
            self._last_vel = vel
            pb.setJointMotorControlArray(self.body, self.jidx, pb.POSITION_CONTROL,
                                         targetPositions=sp.tolist(), targetVelocities=vel,
                                         forces=[self.force] * 5, positionGains=[self.kp] * 5,
                                         velocityGains=[1.0] * 5, physicsClientId=c)
        off = range(5) if not self.motors_on else sorted(self.released)
        if off:
            pb.setJointMotorControlArray(self.body, [self.jidx[k] for k in off], pb.VELOCITY_CONTROL,
                                         targetVelocities=[0.0] * len(off), forces=[self.off_friction] * len(off),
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
