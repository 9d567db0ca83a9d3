"""The rats_core node (ROS wiring around :class:`rats.core.Core`).

Private parameters (:data:`CORE_DEFAULTS`, typed by them; core.launch loads config/rats_core.yaml):
  ~memory_file   path of the persisted global memory ("" = $ROS_HOME/rats/memory.json)
  ~lost_after    s wall time, a member silent this long is lost and a task using it aborts (5)
  ~bid_timeout   s, how long the contract net waits for /<member>/cost bids (2)
  ~connect_timeout  s, how long a step waits for a member's action server to connect (5)
  ~handover_module  Python module imported at start that registers the handover core task with
                    rats.handover.set_handover(fn) (default "": the stub in rats.handover)

Serves /rats_core/register, /unregister, /memory/{get,set,delete,list}; publishes the latched
/rats_core/epoch (new at every start), /rats_core/memory/changes, /rats_core/progress (JSON
events, for `rats watch`) and its own heartbeat on /rats/heartbeat; runs tasks through its
action server /rats_core/rats (actions ``run_task`` {task: YAML text}, ``check_task``,
``members``, ``safe``).
"""
import importlib
import json
import os
import sys
import threading
import time

import actionlib
import rospkg
import rospy
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode
from rats_msgs.msg import Heartbeat, MemoryChange, RatsAction
from rats_msgs.srv import (Cost, MemoryDelete, MemoryDeleteResponse, MemoryGet, MemoryGetResponse, MemoryList,
                           MemoryListResponse, MemorySet, MemorySetResponse, Register, RegisterResponse, Unregister,
                           UnregisterResponse)
from ros_helpers import params
from ros_helpers.ros_io import load_params
from std_msgs.msg import String

from rats import names
from rats.action import Action
from rats.core import Core
from rats.errors import RatsError
from rats.goal_threads import GoalThreads
from rats.member import Member
from rats.memory import MemoryStore, decode_value
from rats.protocol import encode
from rats.ros_io.client import RatsClient
from rats.ros_io.log import RospyLog, pin_rosout_param
from rats.ros_io.master import id_in_use, node_alive


CORE_DEFAULTS = params.declared("rats", "rats_core")   # config/rats_core.yaml: every ~param, its unit


class RunTask(Action):
    id = "run_task"
    description = "run a task file: params {task: YAML content}"
    schema = {"type": "object", "required": ["task"], "properties": {"task": {"type": "string"}}}

    def execute(self, ctx):
        return self.member.core.run_task_text(ctx.params["task"], ctx._feedback_cb, ctx.cancel_event)


class CheckTask(Action):
    id = "check_task"
    description = "validate a task file against the schema and the registry without running it"
    schema = RunTask.schema

    def execute(self, ctx):
        t = self.member.core.load_task(ctx.params["task"])
        return {"task": t.id, "steps": len(t.steps())}


class Members(Action):
    id = "members"
    description = "the registry: members, their actions, liveness"
    schema = {"type": "object"}

    def execute(self, ctx):
        return {"epoch": self.member.core.epoch, "members": self.member.core.registry()}


class CoreSafe(Action):
    id = "safe"
    description = "tell every live member to go to its safe state"
    schema = {"type": "object"}

    def execute(self, ctx):
        return {"told": self.member.core.make_safe(set(self.member.core.members), "requested")}


class CoreNode:
    def __init__(self):
        self.R = dict(get=MemoryGetResponse, set=MemorySetResponse, delete=MemoryDeleteResponse,
                      list=MemoryListResponse, register=RegisterResponse, unregister=UnregisterResponse)
        cfg = load_params(CORE_DEFAULTS)
        handover_module = cfg["handover_module"]
        if handover_module:
            importlib.import_module(handover_module)   # configured by the user, never by a task file
            rospy.loginfo("rats_core: handover task from %s", handover_module)
        default_file = os.path.join(rospkg.get_ros_home(), "rats", "memory.json")
        self.memory_file = os.path.expanduser(cfg["memory_file"] or default_file)
        lost_after, bid_timeout = cfg["lost_after"], cfg["bid_timeout"]
        self.client = RatsClient(connect_timeout=cfg["connect_timeout"])
        self.changes_pub = rospy.Publisher(names.MEMORY_CHANGES, MemoryChange, queue_size=100)
        self.progress_pub = rospy.Publisher(names.PROGRESS, String, queue_size=100)
        memory = MemoryStore(self.memory_file, on_change=self._on_change)
        if memory.load_warning:
            rospy.logerr("rats_core: %s", memory.load_warning)
        self.core = Core(memory, send=self._send, bid=self._bid, lost_after=lost_after, bid_timeout=bid_timeout,
                         node_alive=self._node_alive, log=self._log, progress=self._progress)
        self.epoch_pub = rospy.Publisher(names.EPOCH, String, queue_size=1, latch=True)
        self.hb_pub = rospy.Publisher(names.HEARTBEAT, Heartbeat, queue_size=10)
        rospy.Subscriber(names.HEARTBEAT, Heartbeat, self._on_heartbeat, queue_size=100)
        self.services = [
            rospy.Service(names.REGISTER, Register, self._on_register),
            rospy.Service(names.UNREGISTER, Unregister, self._on_unregister),
            rospy.Service(names.MEMORY_GET, MemoryGet, self._on_get),
            rospy.Service(names.MEMORY_SET, MemorySet, self._on_set),
            rospy.Service(names.MEMORY_DELETE, MemoryDelete, self._on_delete),
            rospy.Service(names.MEMORY_LIST, MemoryList, self._on_list),
        ]
        self.front = Member(names.CORE_NODE, actions=[RunTask(), CheckTask(), Members(), CoreSafe()])
        self.front.core = self.core
        self.front.memory = memory
        self.front.log = RospyLog(rospy)
        self.goals = GoalThreads(names.CORE_NODE, self.front.handle_goal)
        self.server = actionlib.ActionServer(names.action_ns(names.CORE_NODE), RatsAction, self.goals.on_goal,
                                             self.goals.on_cancel, auto_start=False)
        self.server.start()
        self.epoch_pub.publish(String(data=self.core.epoch))
        self._stop = threading.Event()
        threading.Thread(target=self._loop, daemon=True, name="rats-core-loop").start()
        rospy.on_shutdown(self._stop.set)
        rospy.loginfo("rats_core: epoch %s, memory %s (%d leaves)", self.core.epoch, self.memory_file,
                      len(memory.list("")))

    # ---- plumbing ---------------------------------------------------------------------------
    def _log(self, level, msg):
        {"info": rospy.loginfo, "warn": rospy.logwarn, "error": rospy.logerr}.get(level, rospy.loginfo)("rats_core: " + msg)

    def _progress(self, event):
        event = dict(event, stamp=time.time())
        try:
            self.progress_pub.publish(String(data=json.dumps(event, default=str)))
        except rospy.ROSException:
            pass

    def _on_change(self, op, path, value):
        try:
            self.changes_pub.publish(MemoryChange(stamp=rospy.Time.from_sec(time.time()), op=op, path=path,
                                                  json="" if op == "delete" else json.dumps(value)))
        except rospy.ROSException:
            pass

    def _node_alive(self, member_id):
        return node_alive(member_id, rospy.get_name(), 1.0)

    def _send(self, agent, action, params, timeout, cancel):
        return self.client.call(agent, action, params, timeout=timeout, cancel_event=cancel)

    def _bid(self, agent, action, params):
        name = names.cost_service(agent)
        try:
            rospy.wait_for_service(name, timeout=self.core.bid_timeout)
            resp = rospy.ServiceProxy(name, Cost)(json=encode(make_envelope(agent, action, params)))
        except (rospy.ROSException, rospy.ServiceException, OSError) as e:
            raise RatsError(ErrorCode.TIMEOUT, "no bid from %s: %s" % (name, e))
        if resp.error_code:
            raise RatsError(resp.error_code, resp.error_message)
        return resp.cost

    def _loop(self):
        next_hb = 0.0
        while not self._stop.wait(0.25) and not rospy.is_shutdown():
            self.core.check_lost()
            now = time.monotonic()
            if now >= next_hb:
                next_hb = now + names.HEARTBEAT_PERIOD_S
                try:
                    self.hb_pub.publish(Heartbeat(stamp=rospy.Time.from_sec(time.time()), member_id=names.CORE_NODE,
                                                  epoch=self.core.epoch, state="idle"))
                except rospy.ROSException:
                    return

    # ---- services ---------------------------------------------------------------------------
    def _on_heartbeat(self, msg):
        if msg.member_id != names.CORE_NODE:
            self.core.heartbeat(msg.member_id, msg.state, msg.epoch)

    def _on_register(self, req):
        try:
            payload = decode_value(req.json, "registration") if req.json else {"member_id": req.member_id}
            code, message = self.core.register(req.member_id, payload)
        except RatsError as e:
            code, message = e.code, e.message
        return self.R["register"](error_code=int(code), error_message=message, epoch=self.core.epoch)

    def _on_unregister(self, req):
        code, message = self.core.unregister(req.member_id)
        return self.R["unregister"](error_code=int(code), error_message=message)

    def _mem(self, kind, fn):
        try:
            return fn()
        except RatsError as e:
            return self.R[kind](error_code=int(e.code), error_message=e.message)

    def _on_get(self, req):
        return self._mem("get", lambda: self.R["get"](error_code=0, error_message="",
                                                      json=json.dumps(self.core.memory.get(req.path))))

    def _on_set(self, req):
        def do():
            self.core.memory.set(req.path, decode_value(req.json, req.path))
            return self.R["set"](error_code=0, error_message="")
        return self._mem("set", do)

    def _on_delete(self, req):
        def do():
            self.core.memory.delete(req.path)
            return self.R["delete"](error_code=0, error_message="")
        return self._mem("delete", do)

    def _on_list(self, req):
        return self._mem("list", lambda: self.R["list"](error_code=0, error_message="", paths=self.core.memory.list(req.path)))

def main(argv=None):
    try:
        why = id_in_use(names.CORE_NODE, check_core=False)
    except RatsError as e:
        print("rats_core: cannot start: %s" % e.message, file=sys.stderr)
        return 2
    if why:
        print("rats_core: another core is running (%s); refusing to start a second one" % why, file=sys.stderr)
        return 3
    rospy.init_node(names.CORE_NODE, argv=argv)
    pin_rosout_param(rospy)
    CoreNode()
    rospy.spin()
    return 0
