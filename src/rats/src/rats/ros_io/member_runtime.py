"""The ROS side of a member (rospy, actionlib): :func:`run_member`, a member node's whole main.

:func:`run_member` adds ROS to a :class:`rats.member.Member`: the duplicate-id check before
``init_node``, an actionlib ``ActionServer`` at ``/<id>/rats`` (every goal in its own thread),
the bid service ``/<id>/cost``, registration with ``/rats_core`` (again whenever
``/rats_core/epoch`` changes), 1 Hz heartbeats on ``/rats/heartbeat``, and the ``safe_state()``
hook after a finished action when the core is gone, and after inactivity.

:class:`MemberRuntime` wires a member to ROS from the modules that do each job:
:mod:`rats.goal_threads` (a thread per goal, at-most-once answers), :mod:`rats.ros_io.memory_client`
(the global memory through the core), :mod:`rats.registration` (registration, heartbeat, epoch),
:mod:`rats.ros_io.master` (the duplicate-id check, who is alive) and :mod:`rats.inactivity`
(when an idle member goes safe).

Private parameters (all optional):
  ~inactivity_timeout  s, call safe_state() after this long without goals (0 = never; default 60)
                       an idle member whose core is gone calls it at once (within ~2-6 s of the loss)
  ~core_timeout        s, the core counts as gone after this long without its heartbeat (5)
  ~heartbeat_period    s, wall time between heartbeats (1)
  ~status_list_timeout s, how long actionlib keeps finished goals in /<id>/rats/status (0.5)

Inactivity never calls safe_state() while a core task that involves this member runs (the
member follows /rats_core/progress); a vanished core ends that.
"""
import sys

import actionlib
import rospy
from rats_msgs.msg import RatsAction
from rats_msgs.srv import Cost, CostResponse
from ros_helpers import params
from ros_helpers.params import load_params

from rats import names
from rats.errors import RatsError
from rats.goal_threads import GoalThreads
from rats.inactivity import Inactivity
from rats.registration import CoreLink
from rats.ros_io.client import RatsClient
from rats.ros_io.log import RospyLog, pin_rosout_param
from rats.ros_io.master import id_in_use, node_alive
from rats.ros_io.memory_client import CoreMemory

RUNTIME_DEFAULTS = params.declared("rats", "member_runtime")   # config/member_runtime.yaml: every ~param, its unit


class MemberRuntime:
    """Wires a :class:`rats.member.Member` to ROS. Create after rospy.init_node."""

    def __init__(self, member):
        self.member = member
        pin_rosout_param(rospy)
        cfg = load_params(RUNTIME_DEFAULTS, "~", rospy.get_param)
        self.inactivity_timeout = cfg["inactivity_timeout"]
        self.core_timeout = cfg["core_timeout"]
        self.heartbeat_period = cfg["heartbeat_period"]
        member.log = RospyLog(rospy)
        member.memory = CoreMemory()
        member.on_start()
        self.client = RatsClient()
        member.caller = self._remote_call

        self.link = CoreLink(rospy, member, self.heartbeat_period, self.core_timeout,
                             state=lambda: self.inactivity.state(), on_tick=lambda: self.inactivity.tick(),
                             node_alive=node_alive)
        self.inactivity = Inactivity(member, self.inactivity_timeout, lambda: self.link.in_task,
                                     self.link.core_lost)
        self.cost_srv = rospy.Service(names.cost_service(member.id), Cost, self._on_cost)
        # terminal goals stay in actionlib's status array for this long (actionlib default 5 s);
        # every transition republishes the whole array, so keep it short under many goals
        status_timeout = names.action_ns(member.id) + "/status_list_timeout"
        if not rospy.has_param(status_timeout):
            rospy.set_param(status_timeout, cfg["status_list_timeout"])
        self.goals = GoalThreads(member.id, member.handle_goal, self.inactivity.goal_started,
                                 self.inactivity.goal_ended)
        self.server = actionlib.ActionServer(names.action_ns(member.id), RatsAction, self.goals.on_goal,
                                             self.goals.on_cancel, auto_start=False)
        self.server.start()
        # low latency (bench/rats_rtt.py): ask for TCP_NODELAY on the goal/cancel links, and write
        # results/feedback/status from the publishing thread instead of a per-link queue thread
        for sub in (self.server.goal_sub, self.server.cancel_sub):
            sub.impl.set_tcp_nodelay(True)
        for pub in (self.server.result_pub, self.server.feedback_pub, self.server.status_pub):
            pub.impl.queue_size = None
        self.link.start()
        rospy.on_shutdown(self.shutdown)

    @property
    def refused(self):
        """Why the core refused the member id ("" if it did not)."""
        return self.link.refused

    @property
    def epoch(self):
        return self.link.epoch

    def _on_cost(self, req):
        code, message, cost = self.member.handle_cost(req.json)
        return CostResponse(error_code=code, error_message=message, cost=cost)

    def _remote_call(self, agent, action, params, timeout, ctx):
        return self.client.call(agent, action, params, timeout=timeout,
                                cancel_event=ctx.cancel_event if ctx is not None else None)

    def shutdown(self):
        self.link.stop()


def run_member(member_factory, argv=None):
    """The whole main of a member node; returns its exit code (0; 2 a bad id; 3 the id is taken or
    refused by the core), never exits itself: a node does ``sys.exit(run_member(Hawk))``."""
    argv = list(sys.argv if argv is None else argv)
    member = member_factory() if callable(member_factory) else member_factory
    for a in argv:
        if a.startswith("__name:="):
            member.id = a.split(":=", 1)[1]
    if not names.ID_RE.match(member.id) or len(member.id) > 64:   # Member() checked its own id; a remap is new
        print("rats: member id %r (from __name:=) must match [a-z][a-z0-9_]* (at most 64 characters)" % member.id,
              file=sys.stderr)
        return 2
    try:
        why = id_in_use(member.id)
    except RatsError as e:
        print("rats: member %s cannot start: %s" % (member.id, e.message), file=sys.stderr)
        return 2
    if why:
        print("rats: member id %r is already taken (%s); refusing to start a duplicate" % (member.id, why),
              file=sys.stderr)
        return 3
    rospy.init_node(member.id, argv=argv)
    runtime = MemberRuntime(member)
    rospy.loginfo("%s: serving %s (%s)", member.id, names.action_ns(member.id), ", ".join(sorted(member.actions)))
    rospy.spin()
    if runtime.refused:
        print("rats: member id %r refused by the core: %s" % (member.id, runtime.refused), file=sys.stderr)
        return 3
    return 0
