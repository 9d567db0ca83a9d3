#!/usr/bin/env python3
"""Debugging aid (issue 10, the receiver's misses): records, beside a running lab, where the held
object truly sits in each gripper. Reads ground truth (allowed in a debugging script, never in a
RATS node). Writes JSON lines to ``~out`` (default /tmp/handover_recorder.jsonl):

* ``sample`` every ``~period`` s (wall): for both arms the joint states, the object's pose in the
  arm's tool frame (x along the fingers' width, y = finger travel, z = approach; mm / deg);
* ``close`` when a gripper is commanded to close, and ``closed`` 1.5 s (sim) later: the same for
  the closing arm, plus its fingers.

    rosrun rats_youbot handover_recorder.py _out:=/tmp/rec.jsonl   (or: python3 handover_recorder.py)
"""
import json
import math
import threading

import numpy as np
import rospy
from brics_actuator.msg import JointPositions
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState

import rats_ik
from lab_sim.testing import rose_arm_base_from_truth
from lab_sim.world import load_config

ARM = ["arm_joint_%d" % i for i in range(1, 6)]
FING = ["gripper_finger_joint_l", "gripper_finger_joint_r"]


def quat_matrix(q):
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


class Recorder:
    def __init__(self):
        self.out = open(rospy.get_param("~out", "/tmp/handover_recorder.jsonl"), "a")
        self.lock = threading.Lock()
        self.js = {}
        self.truth = {}
        t = load_config()["robots"]["dummy"]["arm_base"]
        self.dummy_base = rats_ik.pose(*t["xyz"], 0.0, 0.0, t["yaw"])
        for r in ("dummy", "rose"):
            rospy.Subscriber("/%s/arm_1/joint_states" % r, JointState, self._js, r, queue_size=5)
            rospy.Subscriber("/%s/arm_1/gripper_controller/position_command" % r, JointPositions, self._grip, r,
                             queue_size=5)
        for w in ("rose", "object"):
            rospy.Subscriber("/lab_sim/ground_truth/" + w, PoseStamped, self._gt, w, queue_size=5)

    def _js(self, m, r):
        self.js[r] = dict(zip(m.name, m.position))

    def _gt(self, m, w):
        self.truth[w] = m.pose

    def tool(self, r):
        j = self.js.get(r)
        if j is None or (r == "rose" and "rose" not in self.truth):
            return None, None
        base = self.dummy_base if r == "dummy" else rose_arm_base_from_truth(self.truth["rose"])
        return base @ rats_ik.fk([j[n] for n in ARM]), [j[n] for n in FING]

    def obj(self):
        p = self.truth.get("object")
        if p is None:
            return None
        T = np.eye(4)
        T[:3, :3] = quat_matrix(p.orientation)
        T[:3, 3] = (p.position.x, p.position.y, p.position.z)
        return T

    def state(self, r):
        T, f = self.tool(r)
        O = self.obj()
        if T is None or O is None:
            return None
        rel = np.linalg.inv(T) @ O
        # the object's axes in the tool frame: long axis (object x) and height (object z)
        return {"tool_map_mm": [round(1000 * v, 2) for v in T[:3, 3]],
                "obj_in_tool_mm": [round(1000 * v, 2) for v in rel[:3, 3]],
                "obj_long_in_tool": [round(v, 4) for v in rel[:3, 0]],
                "obj_up_in_tool": [round(v, 4) for v in rel[:3, 2]],
                "fingers_mm": [round(1000 * v, 2) for v in f],
                "obj_map_mm": [round(1000 * v, 2) for v in O[:3, 3]]}

    def write(self, kind, **kw):
        rec = {"kind": kind, "t": round(rospy.get_time(), 3)}
        rec.update(kw)
        with self.lock:
            self.out.write(json.dumps(rec) + "\n")
            self.out.flush()

    def _grip(self, m, r):
        v = [p.value for p in m.positions]
        if v and max(v) < 0.005:
            other = "rose" if r == "dummy" else "dummy"
            self.write("close", robot=r, me=self.state(r), other=self.state(other))
            threading.Thread(target=self._after, args=(r, other), daemon=True).start()
        elif v:
            self.write("open", robot=r, me=self.state(r))

    def _after(self, r, other):
        t0 = rospy.get_time()
        wall = rospy.Time  # noqa
        import time
        deadline = time.monotonic() + 20.0
        while rospy.get_time() < t0 + 1.5 and time.monotonic() < deadline and not rospy.is_shutdown():
            time.sleep(0.02)
        self.write("closed", robot=r, me=self.state(r), other=self.state(other))

    def spin(self):
        period = float(rospy.get_param("~period", 0.5))
        import time
        while not rospy.is_shutdown():
            self.write("sample", dummy=self.state("dummy"), rose=self.state("rose"))
            time.sleep(period)


if __name__ == "__main__":
    rospy.init_node("handover_recorder")
    Recorder().spin()
