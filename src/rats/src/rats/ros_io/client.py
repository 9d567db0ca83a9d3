"""RatsClient: call a member's action over actionlib with low latency (rospy needed).

Speaks the actionlib wire protocol of ``rats_msgs/RatsAction`` directly (goal/cancel
publishers, result/feedback/status subscribers with TCP_NODELAY) and wakes the caller on an
event when the result arrives, instead of SimpleActionClient's polling — see bench/rats_rtt.py.
Any actionlib ActionServer (the members', rats_msgs.ros_io's echo server) answers it.

    client = RatsClient()
    params = client.call("hawk", "find_obj", {"object": {"$ref": "objects/eraser"}}, timeout=30)
"""
import itertools
import os
import threading
import time

import rospy
from actionlib_msgs.msg import GoalID, GoalStatus
from rats_msgs.envelope import make_envelope
from rats_msgs.error_codes import ErrorCode
from rats_msgs.msg import RatsActionFeedback, RatsActionGoal, RatsActionResult

from rats.errors import RatsError
from rats.protocol import encode, parse_message
from rats.ros_io import master
from rats.server_watch import ServerWatch

_TERMINAL = (GoalStatus.PREEMPTED, GoalStatus.SUCCEEDED, GoalStatus.ABORTED, GoalStatus.REJECTED,
             GoalStatus.RECALLED, GoalStatus.LOST)


RESEND_MAX_S = 2.0   # s wall, longest gap between re-sends of a goal nobody acknowledged yet


def _server_node(ns):
    """The node that serves an action namespace ``/<member>/rats`` (the member id is the node name)."""
    return ns[:-len("/rats")].lstrip("/") if ns.endswith("/rats") else ""


class _Pending:
    __slots__ = ("event", "result", "status", "feedback_cb", "acked")

    def __init__(self, feedback_cb):
        self.event = threading.Event()
        self.result = None
        self.status = None
        self.feedback_cb = feedback_cb
        self.acked = False


class _Connection:
    """Publishers/subscribers for one action namespace (e.g. ``/hawk/rats``)."""

    def __init__(self, ns):
        self.ns = ns.rstrip("/")
        self.pending = {}
        self.lock = threading.Lock()
        self.goal_pub = rospy.Publisher(self.ns + "/goal", RatsActionGoal, queue_size=100)
        self.cancel_pub = rospy.Publisher(self.ns + "/cancel", GoalID, queue_size=100)
        for pub in (self.goal_pub, self.cancel_pub):
            pub.impl.queue_size = None   # write in the caller's thread: one thread hop less per goal
        self.result_sub = rospy.Subscriber(self.ns + "/result", RatsActionResult, self._on_result,
                                           queue_size=100, tcp_nodelay=True)
        self.feedback_sub = rospy.Subscriber(self.ns + "/feedback", RatsActionFeedback, self._on_feedback,
                                             queue_size=100, tcp_nodelay=True)

    def server_uri(self):
        """The XML-RPC URI of the node whose result link we hold ('' if none): which process serves."""
        impl = self.result_sub.impl
        for c in list((impl.connections if impl is not None else None) or []):
            if getattr(c, "header", None) is not None and not c.done:
                return getattr(c, "endpoint_id", "") or ""
        return ""

    def connected(self):
        # no /status subscription: the server's status array grows with every recent goal and
        # decoding it per goal costs more than the round trip itself.
        # rospy counts a subscriber's link before its TCP handshake (it adds the transport first);
        # a result published before the handshake is lost for good (the server ignores the re-sent
        # goal id while it remembers the goal), so the result link counts once its handshake is done.
        impl = self.result_sub.impl
        links = list((impl.connections if impl is not None else None) or [])
        return self.goal_pub.get_num_connections() > 0 and any(
            getattr(c, "header", None) is not None and not c.done for c in links)

    def wait_connected(self, timeout):
        deadline = time.monotonic() + timeout
        while not self.connected():
            if time.monotonic() > deadline or rospy.is_shutdown():
                return False
            time.sleep(0.005)
        return True

    def _on_result(self, msg):
        with self.lock:
            p = self.pending.get(msg.status.goal_id.id)
        if p is not None:
            p.status = msg.status.status
            p.result = msg.result.json
            p.event.set()

    def _on_feedback(self, msg):
        with self.lock:
            p = self.pending.get(msg.status.goal_id.id)
        if p is not None:
            p.acked = True
        if p is not None and p.feedback_cb is not None:
            try:
                p.feedback_cb(parse_message(msg.feedback.json))
            except RatsError:
                pass

    def close(self):
        for x in (self.goal_pub, self.cancel_pub, self.result_sub, self.feedback_sub):
            try:
                x.unregister()
            except Exception:
                pass


class RatsClient:
    """Calls ``/<member>/rats``; one instance per process is enough (thread-safe).

    The goal header's ``agent_id`` is the target member, ``goal_id`` is unique per process.
    """

    _ids = itertools.count(1)

    def __init__(self, connect_timeout=5.0, node_uri=None):
        self.connect_timeout = connect_timeout
        self._node_uri = node_uri
        self._conns = {}
        self._lock = threading.Lock()
        self._prefix = "%s-%d-" % (rospy.get_name().strip("/") or "rats", os.getpid())

    def connection(self, member):
        ns = member if member.startswith("/") else "/%s/rats" % member
        with self._lock:
            c = self._conns.get(ns)
            if c is None:
                c = self._conns[ns] = _Connection(ns)
        return c

    def send_text(self, member, text, timeout=None, feedback_cb=None, cancel_event=None, goal_id=None,
                  connect_timeout=None):
        """Send a raw goal string; returns (actionlib status, result JSON string).

        RatsError(UNKNOWN_ACTION) if no server answers at ``/<member>/rats`` within the
        connect timeout, RatsError(TIMEOUT) if no result within ``timeout`` (the goal is then
        canceled), RatsError(MEMBER_LOST) as soon as the server's node is gone while we wait (its
        result link closed and its node no longer answers, or another process now has its name:
        killed, crashed, restarted — the goal died with it) — a link that is only slow or cut keeps
        waiting, the member's heartbeat tells that case.
        """
        conn = self.connection(member)
        ct = self.connect_timeout if connect_timeout is None else connect_timeout
        if not conn.wait_connected(ct):
            raise RatsError(ErrorCode.UNKNOWN_ACTION, "no RATS member serves %s (waited %.1f s)" % (conn.ns, ct))
        gid = goal_id or "%s%d" % (self._prefix, next(self._ids))
        pending = _Pending(feedback_cb)
        with conn.lock:
            conn.pending[gid] = pending
        try:
            now = rospy.Time.now()
            msg = RatsActionGoal()
            msg.header.stamp = now
            msg.goal_id = GoalID(stamp=now, id=gid)
            msg.goal.json = text
            conn.goal_pub.publish(msg)
            start = time.monotonic()
            deadline = None if timeout is None else start + timeout
            # rospy can drop a message sent while a fresh connection is still being set up; the
            # server ignores a goal id it already tracks, so re-sending until we hear of the goal
            # (feedback or result) is safe and cures that race
            resend_at = start + 0.5
            watch = ServerWatch(_server_node(conn.ns), conn.server_uri(), self.node_uri)
            while True:
                wait = 0.1
                now_m = time.monotonic()
                lost = watch.lost(now_m, conn.connected(), conn.server_uri())
                if lost:
                    raise RatsError(ErrorCode.MEMBER_LOST, "%s: %s while the goal ran" % (conn.ns, lost),
                                    {"lost_member": watch.node})
                if not pending.acked and now_m >= resend_at and not pending.event.is_set():
                    conn.goal_pub.publish(msg)
                    # back off, but never more than RESEND_MAX_S apart: after a link outage the
                    # goal must get through soon (a re-sent id never runs twice: GoalThreads)
                    resend_at = now_m + min(2 * (now_m - start), RESEND_MAX_S)
                if deadline is not None:
                    wait = min(wait, deadline - time.monotonic())
                    if wait <= 0:
                        conn.cancel_pub.publish(GoalID(stamp=rospy.Time(), id=gid))
                        raise RatsError(ErrorCode.TIMEOUT, "%s: no result within %.1f s (goal canceled)"
                                        % (conn.ns, timeout))
                if pending.event.wait(wait):
                    return pending.status, pending.result
                if cancel_event is not None and cancel_event.is_set():
                    conn.cancel_pub.publish(GoalID(stamp=rospy.Time(), id=gid))
                    cancel_event = None  # keep waiting for the canceled result
                if rospy.is_shutdown():
                    raise RatsError(ErrorCode.ABORTED_BY_CORE, "ROS is shutting down")
        except KeyboardInterrupt:   # Ctrl-C in the console: cancel the goal, then stop
            conn.cancel_pub.publish(GoalID(stamp=rospy.Time(), id=gid))
            raise
        finally:
            with conn.lock:
                conn.pending.pop(gid, None)

    def node_uri(self, node):
        """The URI of the running ``/<node>``, None if none answers. Bounded (1 s per call)."""
        if self._node_uri is not None:
            return self._node_uri(node)
        return master.node_uri(node, rospy.get_name(), 1.0)

    def call_envelope(self, member, action, params=None, timeout=None, feedback_cb=None, cancel_event=None):
        """Returns the result envelope (dict), failed or not; RatsError only for transport problems."""
        gid = "%s%d" % (self._prefix, next(self._ids))
        text = encode(make_envelope(member.strip("/").split("/")[0], action, params or {}, goal_id=gid))
        status, result = self.send_text(member, text, timeout, feedback_cb, cancel_event, goal_id=gid)
        try:
            return parse_message(result)
        except RatsError as e:
            if status == GoalStatus.SUCCEEDED:
                raise RatsError(e.code, "%s answered a malformed result: %s" % (member, e.message))
            return make_envelope(member, action, {}, error_code=ErrorCode.ABORTED_BY_CORE if status in
                                 (GoalStatus.PREEMPTED, GoalStatus.RECALLED) else ErrorCode.HARDWARE,
                                 error_message="goal ended with actionlib status %d and no RATS result" % status)

    def call(self, member, action, params=None, timeout=None, feedback_cb=None, cancel_event=None):
        """Result params (dict) of a successful call; RatsError(code, message) otherwise."""
        env = self.call_envelope(member, action, params, timeout, feedback_cb, cancel_event)
        h = env["header"]
        code = h.get("error_code", 0)
        if code:
            raise RatsError(code, "%s/%s: %s" % (member, action, h.get("error_message", "")), env.get("params"))
        return env["params"]

    def close(self):
        with self._lock:
            for c in self._conns.values():
                c.close()
            self._conns.clear()
