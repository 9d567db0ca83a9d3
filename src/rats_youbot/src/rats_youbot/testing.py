"""A fake youBot arm and a fake clock for unit tests (no ROS, no master).

    clock = FakeClock()
    arm = FakeArm(clock, q=rats_ik.FOLD)          # moves towards commands at π/2 rad/s of fake time
    io = arm.io()                                 # what ArmMember / the watchers need
    member = ArmMember("dummy", io=io)

Faults to inject: ``arm.drop_commands = n`` (the next n arm commands are lost; ``arm.drop_gripper_commands``
the same for the gripper), ``arm.block(j,
until_resends=k)`` (joint j is stuck until the k-th command after now), ``arm.frozen = True``
(nothing moves), ``arm.object_width`` (m; fingers stop on it when closing), ``arm.silent = True``
(no more joint states), ``clock.rate`` (motion time per wall time; 0 = a dead simulator).
"""
import numpy as np

from rats_youbot.arm import GRIPPER_MAX, VELOCITY_LIMIT


class FakeClock:
    """Motion time and wall time that advance only in sleep(): motion by rate × wall."""

    def __init__(self, t=100.0, rate=1.0):
        self.t = float(t)
        self.w = 1000.0
        self.rate = float(rate)
        self.hooks = []

    def now(self):
        return self.t

    def wall(self):
        return self.w

    def sleep(self, seconds):
        dt = float(seconds) * self.rate
        self.w += float(seconds)
        self.t += dt
        for h in list(self.hooks):
            h(dt)


class FakeArm:
    """Five joints following position commands at ``velocity``; two fingers at ``finger_speed``."""

    def __init__(self, clock, q=None, velocity=VELOCITY_LIMIT, finger_speed=0.02, fingers=(0.0, 0.0)):
        import rats_ik
        self.clock = clock
        self.q = np.array(rats_ik.FOLD if q is None else q, float)
        self.target = self.q.copy()
        self.f = np.array(fingers, float)
        self.f_target = self.f.copy()
        self.velocity = velocity
        self.finger_speed = finger_speed
        self.arm_commands = []
        self.gripper_commands = []
        self.drop_commands = 0
        self.drop_gripper_commands = 0
        self.frozen = False
        self.silent = False
        self.object_width = None
        self.offset = np.zeros(5)      # steady-state error the arm settles at
        self._blocked = {}             # joint -> command count at which it frees
        clock.hooks.append(self.step)

    def block(self, joint, until_resends=1):
        self._blocked[joint] = len(self.arm_commands) + int(until_resends) + 1

    # -- driver side ---------------------------------------------------------------------------
    def send_arm(self, q):
        self.arm_commands.append(np.array(q, float))
        if self.drop_commands > 0:
            self.drop_commands -= 1
            return
        self.target = np.array(q, float)

    def send_gripper(self, left, right):
        self.gripper_commands.append((float(left), float(right)))
        if self.drop_gripper_commands > 0:
            self.drop_gripper_commands -= 1
            return
        self.f_target = np.array([left, right], float)

    def step(self, dt):
        if self.frozen:
            return
        goal = self.target + self.offset
        d = np.clip(goal - self.q, -self.velocity * dt, self.velocity * dt)
        for j, until in list(self._blocked.items()):
            if len(self.arm_commands) >= until:
                del self._blocked[j]
            else:
                d[j] = 0.0
        self.q = self.q + d
        lo = 0.0
        if self.object_width is not None:
            lo = self.object_width / 2.0
        stop = np.maximum(self.f_target, lo) if np.all(self.f_target < self.f) else self.f_target
        df = np.clip(stop - self.f, -self.finger_speed * dt, self.finger_speed * dt)
        self.f = np.clip(self.f + df, 0.0, GRIPPER_MAX)

    def joints(self):
        return None if self.silent else (self.q.copy(), self.clock.wall())

    def fingers(self):
        return None if self.silent else (self.f.copy(), self.clock.wall())

    def io(self):
        return FakeIO(self)


class FakeIO:
    """The I/O interface ArmMember uses (the ROS one is rats_youbot.ros_io.arm.RosArmIO)."""

    def __init__(self, arm):
        self.arm = arm
        self.clock = arm.clock
        self.local_frame = "arm_link_0"
        self.transforms = {}   # (target, source) -> 4x4 for lookup()

    def joints(self):
        return self.arm.joints()

    def fingers(self):
        return self.arm.fingers()

    def send_arm(self, q):
        self.arm.send_arm(q)

    def send_gripper(self, left, right):
        self.arm.send_gripper(left, right)

    def follow(self, local, T_map_local):
        """The arm frame is ``local`` and lies in map at ``T_map_local()`` (4x4), asked at every
        lookup (an arm on a moving base)."""
        self.local_frame = local
        self.transforms[("map", local)] = T_map_local
        self.transforms[(local, "map")] = lambda: np.linalg.inv(T_map_local())
        return self

    def lookup(self, target, source, timeout):
        try:
            T = self.transforms[(target, source)]
        except KeyError:
            raise LookupError("no transform %s <- %s" % (target, source))
        return np.array(T() if callable(T) else T, float)


# ---- rostest helpers (rospy needed; imported lazily) -------------------------------------------
def registered_members(client):
    """The ids rats_core lists now (an empty set while it does not answer), for bounded waits."""
    from rats import RatsError
    try:
        return set(client.call("rats_core", "members", {}, timeout=5.0).get("members", {}))
    except RatsError:
        return set()


def remove_test_memory(prefix):
    """Delete the core's memory directory of a rostest when it lies under ``prefix`` (/tmp/...)."""
    import os
    import shutil
    import rospy
    d = os.path.dirname(rospy.get_param("/rats_core/memory_file", ""))
    if d.startswith(prefix):
        shutil.rmtree(d, ignore_errors=True)


def connect_arm_lab(node_name, lab_client, robots=("dummy", "rose"), timeout=60.0):
    """A rostest's start against the driver topics with the arm members: ``rospy.init_node(node_name)``,
    a RatsClient and ``lab_client(robot)`` per robot (``lab_sim.testing.LabClient``: passed in, so
    that rats_youbot needs no simulator); waits (each wait at most ``timeout`` s, wall) for every
    robot's joint states (``.js.msg``) and for every robot's member to be registered with the
    core. Returns ``(client, {robot: lab client})``; AssertionError names what did not come."""
    import rospy
    from rats.ros_io.client import RatsClient
    from ros_helpers.processes import wait_until
    rospy.init_node(node_name)
    client = RatsClient(connect_timeout=30.0)
    lab = {r: lab_client(r) for r in robots}
    for r, c in lab.items():
        assert wait_until(lambda: c.js.msg is not None, timeout), "no joint states from lab_sim for " + r
    assert wait_until(lambda: registered_members(client) >= set(robots), timeout), \
        "members %s not registered within %.0f s" % (", ".join(robots), timeout)
    return client, lab
