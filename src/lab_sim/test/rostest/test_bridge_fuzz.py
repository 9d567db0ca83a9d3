#!/usr/bin/env python3
"""rostest: fuzzing the lab bridge's driver topics (issue 12 item 5).

hypothesis sends brics_actuator JointPositions (arm and gripper) and JointVelocities to both
robots and geometry_msgs/Twist to /rose/cmd_vel: NaN / inf, huge values, values on and beyond the
limits, unknown and near-miss joint uris, wrong units, empty commands, duplicated joints, any
text, any Poison and time stamps. Each input is followed on the same topic by a sentinel the
bridge must refuse (an unknown joint ``fuzz_sentinel_<n>``; for cmd_vel a NaN twist tagged with
n), so the refusals lab_sim reports on ``/<robot>/lab_sim/rejected`` between two sentinels belong
to that input. They must equal what the driver's rules (SPEC §10 "Driver faithfulness", read
from upstream YouBotOODLWrapper / YouBotJoint::setData / JointLimitMonitor) say for it, as a
multiset of (joint, reason) — the oracle below is written from those rules, not from
lab_sim.commands (only the limit values come from lab.yaml). Afterwards lab_sim must still be
running and answering: /clock advances, joint states are fresh, /lab_sim/reset answers and a
valid command still moves the arm.

Size: RATS_BRIDGE_FUZZ_EXAMPLES per input kind (4 kinds; CI 260 -> 1040 inputs;
bench/fuzz_load.py 2500 -> 10 000).
"""
import collections
import json
import math
import os
import sys
import threading
import time
import unittest

import rospy
import rostest
from brics_actuator.msg import JointPositions, JointValue, JointVelocities, Poison
from geometry_msgs.msg import Twist, Vector3
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from std_msgs.msg import String

from lab_sim import commands
from lab_sim.srv import Reset
from youbot_lab_description.urdf import load_geometry
from lab_sim.testing import ARM_JOINTS, FINGERS, LabClient, SimClock
from ros_helpers.processes import wait_until
from lab_sim.world import load_config


N = int(os.environ.get("RATS_BRIDGE_FUZZ_EXAMPLES", "260"))
FUZZ = settings(max_examples=N, deadline=None, suppress_health_check=list(HealthCheck), database=None,
                derandomize=True)
SENTINEL_WAIT_S = 30.0   # wall: a loaded machine may stall the bridge for seconds, never for this long
STATS = collections.Counter()

CFG = load_config()
ARM_LIMITS = commands.driver_limits(CFG["driver"]).limits                # strict (lo, hi), rad
GRIP_LO = float(CFG["driver"]["gripper"].get("bar_spacing_offset", 0.0))
GRIP_HI = GRIP_LO + float(CFG["driver"]["gripper"]["max_travel"])          # inclusive, m
VMAX = float(load_geometry()["velocity_limit"])                           # rad/s (youbot_arm.yaml)
MAX_SPEED = float(CFG["robots"]["rose"].get("max_speed", 0.8))
MAX_YAW_RATE = float(CFG["robots"]["rose"].get("max_yaw_rate", 1.5))

# ---- inputs -------------------------------------------------------------------------------------
edges = [v for lo, hi in ARM_LIMITS.values() for v in (lo, hi, math.nextafter(lo, 1e9), math.nextafter(hi, -1e9))]
values = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-7.0, 7.0),
                   st.floats(-0.02, 0.02), st.sampled_from(edges + [GRIP_LO, GRIP_HI, 0.0, -0.0, 1e308, -1e308]),
                   st.sampled_from([float("nan"), float("inf"), float("-inf")]))
names = st.one_of(st.sampled_from(ARM_JOINTS + FINGERS), st.sampled_from(ARM_JOINTS + FINGERS),
                  st.sampled_from(["arm_joint_0", "arm_joint_6", "ARM_JOINT_1", "arm_joint_1 ", "", "wheel_joint_fl",
                                   "gripper_finger_joint", "/arm_joint_2"]), st.text(max_size=24))
units = st.one_of(st.sampled_from(["rad", "m", "s^-1 rad", "rad/s", "deg", "", "RAD", "mm", "s^-1 m"]),
                  st.text(max_size=10))
stamps = st.builds(lambda s, n: rospy.Time(s, n), st.integers(0, 2**32 - 1), st.integers(0, 999999999))


def entry_lists(unit):
    """Up to 6 entries, most with the topic's own unit (else the limit rules would rarely run).
    At most 6: with the sentinel at most 7 reports per input, below the rejected topic's publisher
    queue (10), so a slow subscriber cannot lose one."""
    entry = st.builds(lambda t, n, u, v: JointValue(timeStamp=t, joint_uri=n, unit=u, value=v),
                      stamps, names, st.one_of(st.just(unit), st.just(unit), units), values)
    return st.lists(entry, max_size=6)


poison = st.builds(Poison, originator=st.text(max_size=20), description=st.text(max_size=20),
                   qos=st.floats(width=32, allow_nan=True, allow_infinity=True))
twists = st.builds(lambda a, b, c, d, e, f: Twist(linear=Vector3(a, b, c), angular=Vector3(d, e, f)),
                   *([st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-1.0, 1.0))] * 6))
robots = st.sampled_from(["dummy", "rose"])


# ---- the driver's rules (SPEC §10), the oracle ---------------------------------------------------
def expected_entries(entries, unit, joints, inside, velocity=False):
    """Multiset of (joint, reason) a brics command should be refused with."""
    if not entries:
        return collections.Counter([(None, commands.EMPTY)])
    out, first = collections.Counter(), {}
    for e in entries:
        if e.unit != unit:
            out[(e.joint_uri, commands.UNIT)] += 1
        elif e.joint_uri in first:
            out[(e.joint_uri, commands.DUPLICATE)] += 1
        elif e.joint_uri not in joints:
            out[(e.joint_uri, commands.UNKNOWN_JOINT)] += 1
        else:
            first[e.joint_uri] = e.value
    for joint, v in first.items():
        if not math.isfinite(v) or (not velocity and not inside(joint, v)):
            out[(joint, commands.LIMIT)] += 1
        elif velocity and abs(v) > VMAX:
            out[(joint, commands.SATURATED)] += 1
    return out


def expected_twist(t):
    vals = (t.linear.x, t.linear.y, t.angular.z)   # the only fields the base uses
    if not all(math.isfinite(v) for v in vals):
        return collections.Counter([(None, commands.LIMIT)])
    if abs(vals[0]) > MAX_SPEED or abs(vals[1]) > MAX_SPEED or abs(vals[2]) > MAX_YAW_RATE:
        return collections.Counter([(None, commands.SATURATED)])
    return collections.Counter()


def arm_inside(joint, v):
    lo, hi = ARM_LIMITS[joint]
    return lo < v < hi


def grip_inside(_joint, v):
    return GRIP_LO <= v <= GRIP_HI


TOPICS = {  # kind -> (topic in the robot's namespace, unit, joints, inside)
    "arm_position": ("arm_1/arm_controller/position_command", commands.ARM_POSITION_UNIT, ARM_JOINTS, arm_inside),
    "arm_velocity": ("arm_1/arm_controller/velocity_command", commands.ARM_VELOCITY_UNIT, ARM_JOINTS, None),
    "gripper_position": ("arm_1/gripper_controller/position_command", commands.GRIPPER_POSITION_UNIT, FINGERS,
                         grip_inside),
    "cmd_vel": ("cmd_vel", None, None, None),
}


class Reports:
    """Every /<robot>/lab_sim/rejected document, in arrival order, per robot and topic."""

    def __init__(self):
        self.cv = threading.Condition()
        self.docs = {r: collections.defaultdict(list) for r in ("dummy", "rose")}
        self.subs = [rospy.Subscriber("/%s/lab_sim/rejected" % r, String, self._cb, callback_args=r, queue_size=1000)
                     for r in ("dummy", "rose")]

    def _cb(self, msg, robot):
        doc = json.loads(msg.data)
        with self.cv:
            self.docs[robot][doc["topic"]].append(doc)
            self.cv.notify_all()


class BridgeFuzz(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        rospy.init_node("test_bridge_fuzz")
        cls.clock = SimClock()
        cls.lab = {r: LabClient(r) for r in ("dummy", "rose")}
        for r, c in cls.lab.items():
            assert c.connected(60.0), "lab_sim's %s driver topics not connected" % r
        cls.reports = Reports()
        assert wait_until(lambda: all(s.get_num_connections() > 0 for s in cls.reports.subs), 30.0), \
            "not connected to /<robot>/lab_sim/rejected"
        cls.n = 0
        cls.pubs = {}
        for r, c in cls.lab.items():
            cls.pubs[(r, "arm_position")] = c.arm_pub
            cls.pubs[(r, "arm_velocity")] = c.vel_pub
            cls.pubs[(r, "gripper_position")] = c.grip_pub
        cls.pubs[("rose", "cmd_vel")] = cls.lab["rose"].cmd_vel

    def send(self, robot, kind, msg, expected):
        """Publish ``msg``, then the sentinel; assert the refusals reported in between."""
        cls = type(self)
        cls.n += 1
        n = cls.n
        topic = TOPICS[kind][0]
        pub = cls.pubs[(robot, kind)]
        pub.publish(msg)
        if kind == "cmd_vel":
            tag = n + 0.5
            pub.publish(Twist(linear=Vector3(float("nan"), tag, 0.0)))
            is_sentinel = lambda d: d["reason"] == commands.LIMIT and repr(tag) in d["message"]  # noqa: E731
        else:
            name = "fuzz_sentinel_%d" % n
            entry = JointValue(timeStamp=rospy.Time(0), joint_uri=name, unit=TOPICS[kind][1], value=0.5)
            pub.publish(JointVelocities(velocities=[entry]) if kind == "arm_velocity"
                        else JointPositions(positions=[entry]))
            is_sentinel = lambda d: d["joint"] == name and d["reason"] == commands.UNKNOWN_JOINT  # noqa: E731
        with self.reports.cv:
            before = list(self.reports.docs[robot][topic])
        got = self._collect(robot, topic, is_sentinel)
        self.assertIsNotNone(got, "input %d (%s %s): lab_sim did not answer the sentinel within %.0f s (before: %s)"
                             % (n, robot, kind, SENTINEL_WAIT_S, before[-3:]))
        seen = collections.Counter((d["joint"], d["reason"]) for d in got)
        self.assertEqual(seen, expected, "input %d: %s %s %s" % (n, robot, kind, msg))
        for d in got:   # a refusal is a refused setpoint exactly when it is a limit
            self.assertEqual(d["refused"], d["reason"] == commands.LIMIT, d)
        STATS["inputs"] += 1
        STATS.update(r for _, r in seen.elements())

    def send_positions(self, robot, kind, es, p):
        _, unit, joints, inside = TOPICS[kind]
        self.send(robot, kind, JointPositions(poisonStamp=p, positions=es), expected_entries(es, unit, joints, inside))

    def _collect(self, robot, topic, is_sentinel):
        deadline = time.monotonic() + SENTINEL_WAIT_S
        cv = self.reports.cv
        with cv:
            while True:
                docs = self.reports.docs[robot][topic]
                hit = next((i for i, d in enumerate(docs) if is_sentinel(d)), None)
                if hit is not None:
                    got = docs[:hit]
                    del docs[:hit + 1]
                    return got
                left = deadline - time.monotonic()
                if left <= 0 or rospy.is_shutdown():
                    return None
                cv.wait(min(left, 0.5))

    @FUZZ
    @given(robots, entry_lists(commands.ARM_POSITION_UNIT), poison)
    def test_1_arm_positions(self, robot, es, p):
        self.send_positions(robot, "arm_position", es, p)

    @FUZZ
    @given(robots, entry_lists(commands.ARM_VELOCITY_UNIT), poison)
    def test_2_arm_velocities(self, robot, es, p):
        _, unit, joints, _ = TOPICS["arm_velocity"]
        self.send(robot, "arm_velocity", JointVelocities(poisonStamp=p, velocities=es),
                  expected_entries(es, unit, joints, None, velocity=True))

    @FUZZ
    @given(robots, entry_lists(commands.GRIPPER_POSITION_UNIT), poison)
    def test_3_gripper_positions(self, robot, es, p):
        self.send_positions(robot, "gripper_position", es, p)

    @FUZZ
    @given(twists)
    def test_4_cmd_vel(self, t):
        self.send("rose", "cmd_vel", t, expected_twist(t))

    def test_5_lab_sim_still_runs_and_answers(self):
        print("bridge fuzz: %d inputs, refusals by reason %s" % (STATS["inputs"], dict(
            (k, v) for k, v in STATS.items() if k != "inputs")), file=sys.stderr, flush=True)
        self.assertGreaterEqual(STATS["inputs"], 4 * N)
        self.lab["rose"].drive(0.0, 0.0, 0.0)
        t0 = self.clock.now()
        self.assertTrue(wait_until(lambda: self.clock.t is not None and self.clock.t > t0 + 0.5, 30.0),
                        "/clock stopped")
        for r, c in self.lab.items():
            stamp = c.js.get().header.stamp.to_sec()
            self.assertTrue(wait_until(lambda: c.js.msg.header.stamp.to_sec() > stamp, 30.0), "%s joint states stale" % r)
        rospy.wait_for_service("/lab_sim/reset", timeout=30.0)
        self.assertTrue(rospy.ServiceProxy("/lab_sim/reset", Reset)(0).success)
        # a valid command still drives the arm (candle, as the driver would do it)
        candle = dict(zip(ARM_JOINTS, load_geometry()["candle"]))
        for r, c in self.lab.items():
            self.assertTrue(c.move_arm(candle, timeout=60.0, tol=0.02), "%s did not reach candle: %s" % (r, c.joints()))


if __name__ == "__main__":
    rostest.rosrun("lab_sim", "bridge_fuzz", BridgeFuzz, sys.argv)
