"""The ROS side of a member (rospy, actionlib): see :func:`rats.member.run_member`.

Private parameters (all optional):
  ~inactivity_timeout  s, call safe_state() after this long without goals (0 = never; default 60)
                       an idle member whose core is gone calls it at once (within ~2-6 s of the loss)
  ~core_timeout        s, the core counts as gone after this long without its heartbeat (5)
  ~heartbeat_period    s, wall time between heartbeats (1)
  ~status_list_timeout s, how long actionlib keeps finished goals in /<id>/rats/status (0.5)

Inactivity never calls safe_state() while a core task that involves this member runs (the
member follows /rats_core/progress); a vanished core ends that.
"""
import collections
import json
import socket
import sys
import threading
import time
import xmlrpc.client

from rats_msgs.error_codes import ErrorCode

from rats import names
from rats.errors import RatsError
from rats.memory import decode_value
from rats.protocol import encode, error_result


class _TimeoutTransport(xmlrpc.client.Transport):
    """XML-RPC over HTTP with a socket timeout for this connection only (socket.setdefaulttimeout
    would change every socket the process opens meanwhile, rospy's included)."""

    def __init__(self, timeout):
        super().__init__()
        self._timeout = timeout

    def make_connection(self, host):
        conn = super().make_connection(host)
        conn.timeout = self._timeout
        return conn


def _proxy(uri, timeout):
    return xmlrpc.client.ServerProxy(uri, transport=_TimeoutTransport(timeout))


def _ping_node(uri, timeout=1.0):
    """True if the node's XML-RPC server at ``uri`` answers getPid within ``timeout`` s."""
    try:
        code, _msg, _pid = _proxy(uri, timeout).getPid("/rats_id_check")
        return code == 1
    except (OSError, xmlrpc.client.Error, ValueError):
        return False


def node_uri(node_name, caller_id, timeout=1.0):
    """The XML-RPC URI of the running ``/<node_name>`` (the master knows it and it answers), else
    None; each call is bounded by ``timeout`` s (a master behind a dead link must not block)."""
    import rosgraph
    try:
        code, _msg, uri = _proxy(rosgraph.get_master_uri(), timeout).lookupNode(caller_id, "/" + node_name)
    except (OSError, xmlrpc.client.Error, ValueError):
        return None
    return uri if code == 1 and _ping_node(uri, timeout) else None


def node_alive(node_name, caller_id, timeout=1.0):
    """True if the master knows ``/<node_name>`` and its XML-RPC server answers (bounded)."""
    return node_uri(node_name, caller_id, timeout) is not None


class GoalThreads:
    """The actionlib ``ActionServer`` callbacks of members and the core alike.

    Every goal runs in its own thread through ``handle_goal(text, feedback, cancel_event,
    goal_id) -> result envelope`` (an error boundary, never raises); a cancel request sets that
    goal's event. The result ends SUCCEEDED (code 0), PREEMPTED (canceled) or ABORTED.
    ``on_start()`` / ``on_end()`` (optional) run in the goal's thread around it.

    At most once: finished goals are remembered with their results (``keep_s`` seconds, at most
    ``keep_max`` ids, oldest dropped first). actionlib forgets a finished goal after
    ``status_list_timeout``; a client whose result was lost re-sends the same goal id, and that
    id is answered with the stored result instead of running the action again. A goal id that
    arrives again while it still runs is answered with the running goal's result when it ends.
    """

    KEEP_S = 600.0      # s wall a finished goal's result is kept (issue 12: 10 min)
    KEEP_MAX = 10000    # finished goal ids kept at most

    def __init__(self, agent_id, handle_goal, on_start=None, on_end=None, keep_s=KEEP_S, keep_max=KEEP_MAX,
                 clock=time.monotonic, spawn=None):
        self.agent_id = agent_id
        self.handle_goal = handle_goal
        self.on_start = on_start
        self.on_end = on_end
        self.keep_s = float(keep_s)
        self.keep_max = int(keep_max)
        self._clock = clock
        self._spawn = spawn or (lambda fn, *args: threading.Thread(target=fn, args=args, name="rats-goal",
                                                                    daemon=True).start())
        self._cancel = {}
        self._extra = {}                          # goal id -> further handles of a running goal
        self._done = collections.OrderedDict()    # goal id -> (finished at, code, canceled, result text, message)
        self._lock = threading.Lock()

    def _prune(self, now):
        while self._done:
            gid, rec = next(iter(self._done.items()))
            if len(self._done) <= self.keep_max and now - rec[0] <= self.keep_s:
                break
            self._done.popitem(last=False)

    def finished(self, gid):
        """The stored (code, canceled, result text, message) of a finished goal, or None."""
        with self._lock:
            self._prune(self._clock())
            rec = self._done.get(gid)
        return None if rec is None else rec[1:]

    def on_goal(self, handle):
        gid = handle.get_goal_id().id
        with self._lock:
            self._prune(self._clock())
            rec = self._done.get(gid)
            running = gid in self._cancel
            if rec is None and running:
                self._extra.setdefault(gid, []).append(handle)
            elif rec is None:
                ev = threading.Event()
                self._cancel[gid] = ev
        handle.set_accepted()
        if rec is not None:
            self._finish(handle, *rec[1:])
        elif not running:
            self._spawn(self._run, handle, gid, ev)

    def on_cancel(self, handle):
        with self._lock:
            ev = self._cancel.get(handle.get_goal_id().id)
        if ev is not None:
            ev.set()

    @staticmethod
    def _finish(handle, code, canceled, text, message):
        from rats_msgs.msg import RatsResult
        msg = RatsResult(json=text)
        try:
            if code == 0:
                handle.set_succeeded(msg)
            elif canceled:
                handle.set_canceled(msg, message)
            else:
                handle.set_aborted(msg, message)
        except Exception:   # a handle actionlib already dropped: nothing left to tell
            pass

    def _run(self, handle, gid, ev):
        from rats_msgs.msg import RatsFeedback

        def feedback(env):
            try:
                handle.publish_feedback(RatsFeedback(json=encode(env)))
            except Exception:
                pass

        if self.on_start is not None:
            self.on_start()
        rec = None
        try:
            env = self.handle_goal(handle.get_goal().json, feedback, ev, gid)
            try:
                text = encode(env)
            except RatsError as e:
                env = error_result(self.agent_id, env["header"]["action_id"], e.code, "result: " + e.message, gid)
                text = encode(env)
            code = env["header"].get("error_code", 0)
            rec = (code, code != 0 and ev.is_set(), text, env["header"].get("error_message", ""))
            with self._lock:   # stored before the result goes out: a re-send can never run it again
                self._done[gid] = (self._clock(),) + rec
                self._prune(self._clock())
            self._finish(handle, *rec)
        finally:
            with self._lock:
                self._cancel.pop(gid, None)
                extra = self._extra.pop(gid, [])
            for h in extra:
                if rec is not None:
                    self._finish(h, *rec)
            if self.on_end is not None:
                self.on_end()


def id_in_use(member_id, check_core=True, timeout=2.0):
    """Why ``member_id`` is taken (str), or "" if free. Asks the master and the core.

    Must run BEFORE rospy.init_node: a new node with the same name would make the master shut
    the older one down (SPEC §4).
    """
    import rosgraph
    master = rosgraph.Master("/rats_id_check")
    try:
        uri = master.lookupNode("/" + member_id)
    except rosgraph.MasterError:
        uri = None
    except (OSError, xmlrpc.client.Error) as e:
        raise RatsError(ErrorCode.HARDWARE, "ROS master %s unreachable: %s" % (rosgraph.get_master_uri(), e))
    if uri and _ping_node(uri, timeout / 2):
        return "a node /%s is running at %s" % (member_id, uri)
    if check_core:
        try:
            svc_uri = master.lookupService(names.REGISTER)
        except (rosgraph.MasterError, OSError, xmlrpc.client.Error):
            svc_uri = None
        if svc_uri:
            try:
                import rospy
                from rats_msgs.srv import Register
                proxy = rospy.ServiceProxy(names.REGISTER, Register)
                resp = proxy(member_id=member_id, json=json.dumps({"member_id": member_id, "check_only": True}))
                if resp.error_code == ErrorCode.BUSY:
                    return "the core says: %s" % resp.error_message
            except Exception:  # a core that cannot answer cannot object
                pass
    return ""


class CoreMemory:
    """The global memory through /rats_core/memory/* (clear RatsError when there is no core)."""

    def __init__(self, timeout=2.0):
        import rospy
        from rats_msgs.srv import MemoryDelete, MemoryGet, MemoryList, MemorySet
        self._rospy = rospy
        self.timeout = timeout
        self._proxies = {}
        self._types = {"get": (names.MEMORY_GET, MemoryGet), "set": (names.MEMORY_SET, MemorySet),
                       "delete": (names.MEMORY_DELETE, MemoryDelete), "list": (names.MEMORY_LIST, MemoryList)}
        self._lock = threading.Lock()

    def _proxy(self, op):
        name, typ = self._types[op]
        with self._lock:
            p = self._proxies.get(op)
            if p is None:
                p = self._proxies[op] = self._rospy.ServiceProxy(name, typ)
        return p

    def _call(self, op, **req):
        name = self._types[op][0]
        try:
            self._rospy.wait_for_service(name, timeout=self.timeout)
        except self._rospy.ROSException:
            raise RatsError(ErrorCode.MEMBER_LOST, "global memory unavailable: no RATS core serves %s" % name)
        try:
            resp = self._proxy(op)(**req)
        except (self._rospy.ServiceException, OSError) as e:
            raise RatsError(ErrorCode.MEMBER_LOST, "global memory unavailable (%s): %s" % (name, e))
        if resp.error_code:
            raise RatsError(resp.error_code, resp.error_message)
        return resp

    _MISSING = object()

    def get(self, path, default=_MISSING):
        try:
            resp = self._call("get", path=path)
        except RatsError as e:
            if e.code == ErrorCode.MISSING_PARAM and default is not CoreMemory._MISSING:
                return default
            raise
        return decode_value(resp.json, path)

    def set(self, path, value):
        try:
            text = json.dumps(value, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise RatsError(ErrorCode.SCHEMA, "value for %r is not JSON: %s" % (path, e))
        self._call("set", path=path, json=text)

    def delete(self, path):
        self._call("delete", path=path)

    def list(self, prefix=""):
        return list(self._call("list", path=prefix).paths)


ROSOUT_TOPICS_PARAM = "/rosout_disable_topics_generation"


def pin_rosout_param(rospy):
    """Make rospy's logging independent of the master. Every rospy log call reads
    ``/rosout_disable_topics_generation`` with ``get_param_cached``, and rospy caches no *missing*
    parameter: each log line then is an XML-RPC call to the master without a timeout, which hangs
    the logging thread for good when the link to the master dies (seen: a member cut from the lab
    host froze in its "safe state" log line until the link came back). Setting the parameter to its
    default (false) once makes it cached. Call after init_node."""
    try:
        if not rospy.has_param(ROSOUT_TOPICS_PARAM):
            rospy.set_param(ROSOUT_TOPICS_PARAM, False)
        rospy.get_param_cached(ROSOUT_TOPICS_PARAM, False)
    except Exception:   # no master right now: logging still works, only without this guard
        pass


class _RospyLog:
    def __init__(self, rospy):
        self.info, self.warn, self.error = rospy.loginfo, rospy.logwarn, rospy.logerr


class MemberRuntime:
    """Wires a :class:`rats.member.Member` to ROS. Create after rospy.init_node."""

    def __init__(self, member):
        import actionlib
        import rospy
        from rats_msgs.msg import Heartbeat, RatsAction
        from rats_msgs.srv import Cost, CostResponse
        from std_msgs.msg import String
        from rats.client import RatsClient

        self.rospy = rospy
        self.member = member
        pin_rosout_param(rospy)
        self.inactivity_timeout = float(rospy.get_param("~inactivity_timeout", 60.0))
        self.core_timeout = float(rospy.get_param("~core_timeout", names.LOST_AFTER_S))
        self.heartbeat_period = float(rospy.get_param("~heartbeat_period", names.HEARTBEAT_PERIOD_S))
        member.log = _RospyLog(rospy)
        member.memory = CoreMemory()
        member.on_start()
        self.client = RatsClient()
        member.caller = self._remote_call
        self.epoch = ""                 # the epoch we are registered under
        self.core_epoch = ""            # the latest epoch seen on /rats_core/epoch
        self.last_core_heartbeat = 0.0  # monotonic
        self.refused = ""
        self.register_sent = False
        self.safe_since_activity = True   # nothing to make safe before the first goal
        self.in_safe_state = False         # safe_state() ran and no goal since (heartbeat "safe")
        self._stop = threading.Event()
        self._register_now = threading.Event()
        self._CostResponse = CostResponse
        self._String = String
        self._Heartbeat = Heartbeat

        self.hb_pub = rospy.Publisher(names.HEARTBEAT, Heartbeat, queue_size=10)
        rospy.Subscriber(names.HEARTBEAT, Heartbeat, self._on_heartbeat, queue_size=50)
        rospy.Subscriber(names.EPOCH, String, self._on_epoch, queue_size=1)
        self.tasks = set()   # core task runs that involve this member (from /rats_core/progress)
        rospy.Subscriber(names.PROGRESS, String, self._on_progress, queue_size=100)
        self.cost_srv = rospy.Service(names.cost_service(member.id), Cost, self._on_cost)
        # terminal goals stay in actionlib's status array for this long (actionlib default 5 s);
        # every transition republishes the whole array, so keep it short under many goals
        status_timeout = names.action_ns(member.id) + "/status_list_timeout"
        if not rospy.has_param(status_timeout):
            rospy.set_param(status_timeout, float(rospy.get_param("~status_list_timeout", 0.5)))
        self.goals = GoalThreads(member.id, member.handle_goal, self._goal_started, self._goal_ended)
        self.server = actionlib.ActionServer(names.action_ns(member.id), RatsAction, self.goals.on_goal,
                                             self.goals.on_cancel, auto_start=False)
        self.server.start()
        # low latency (bench/rats_rtt.py): ask for TCP_NODELAY on the goal/cancel links, and write
        # results/feedback/status from the publishing thread instead of a per-link queue thread
        for sub in (self.server.goal_sub, self.server.cancel_sub):
            sub.impl.set_tcp_nodelay(True)
        for pub in (self.server.result_pub, self.server.feedback_pub, self.server.status_pub):
            pub.impl.queue_size = None
        self._threads = [threading.Thread(target=self._heartbeat_loop, name="rats-heartbeat", daemon=True),
                         threading.Thread(target=self._register_loop, name="rats-register", daemon=True)]
        for t in self._threads:
            t.start()
        rospy.on_shutdown(self.shutdown)

    # ---- core presence ----------------------------------------------------------------------
    def core_alive(self):
        return time.monotonic() - self.last_core_heartbeat < self.core_timeout

    def core_gone(self):
        """The core was seen and now is not: silent too long, or its node no longer answers."""
        if self.last_core_heartbeat <= 0:
            return False
        if not self.core_alive():
            return True
        return not node_alive(names.CORE_NODE, self.rospy.get_name(), 0.5)

    def core_lost(self):
        """Cheap check for the heartbeat loop: the core was seen, and its heartbeat is older than
        ``~core_timeout`` — or late by half a period and its node no longer answers (a killed core
        is noticed within ~2 s instead of 5)."""
        if self.last_core_heartbeat <= 0:
            return False
        age = time.monotonic() - self.last_core_heartbeat
        if age >= self.core_timeout:
            return True
        return age > 1.5 * self.heartbeat_period and not node_alive(names.CORE_NODE, self.rospy.get_name(), 0.5)

    def _on_heartbeat(self, msg):
        if msg.member_id == names.CORE_NODE:
            self.last_core_heartbeat = time.monotonic()
            if msg.epoch and msg.epoch != self.epoch:
                self.core_epoch = msg.epoch
                self.tasks.clear()   # a new core runs none of the old core's tasks
                self._register_now.set()

    def _on_epoch(self, msg):
        self.core_epoch = msg.data
        self.last_core_heartbeat = time.monotonic()
        if msg.data != self.epoch:
            self._register_now.set()

    def _on_progress(self, msg):
        try:
            e = json.loads(msg.data)
        except ValueError:
            return
        if not isinstance(e, dict) or self.member.id not in (e.get("members") or []):
            return
        if e.get("event") == "task_start":
            self.tasks.add(e.get("run"))
        elif e.get("event") == "task_end":
            self.tasks.discard(e.get("run"))

    @property
    def in_task(self):
        if self.tasks and self.core_gone():
            self.tasks.clear()
        return bool(self.tasks)

    def _register_loop(self):
        from rats_msgs.srv import Register
        rospy = self.rospy
        proxy = rospy.ServiceProxy(names.REGISTER, Register)
        payload = json.dumps(self.member.describe())
        first = True
        while not self._stop.is_set() and not rospy.is_shutdown():
            need = not self.epoch or (self.core_epoch and self.core_epoch != self.epoch)
            if need:
                try:
                    rospy.wait_for_service(names.REGISTER, timeout=0.5)
                    self.register_sent = True    # the core may list us before we read its answer
                    resp = proxy(member_id=self.member.id, json=payload)
                    if resp.error_code == 0:
                        self.epoch = resp.epoch
                        self.core_epoch = self.core_epoch or resp.epoch
                        self.last_core_heartbeat = time.monotonic()
                        rospy.loginfo("%s: registered with %s (epoch %s)", self.member.id, names.CORE_NODE, resp.epoch)
                    elif resp.error_code == ErrorCode.BUSY:
                        self.refused = resp.error_message
                        rospy.logfatal("%s: the core refused the id: %s; exiting", self.member.id, resp.error_message)
                        rospy.signal_shutdown("member id refused by the core")
                        return
                    else:
                        rospy.logwarn("%s: registration refused: %s", self.member.id, resp.error_message)
                except rospy.ROSException:
                    if first:
                        rospy.loginfo("%s: no %s yet; serving actions alone (memory unavailable)",
                                      self.member.id, names.CORE_NODE)
                except (rospy.ServiceException, OSError) as e:
                    rospy.logwarn("%s: registration failed: %s", self.member.id, e)
                first = False
            self._register_now.wait(0.5)
            self._register_now.clear()

    def _heartbeat_loop(self):
        rospy = self.rospy
        while not self._stop.wait(self.heartbeat_period) and not rospy.is_shutdown():
            state = "busy" if self.member.busy else ("safe" if self.in_safe_state else "idle")
            try:
                self.hb_pub.publish(self._Heartbeat(stamp=rospy.Time.from_sec(time.time()),
                                                    member_id=self.member.id, epoch=self.epoch, state=state))
            except rospy.ROSException:
                return
            idle_for = time.monotonic() - self.member.last_activity
            if (self.inactivity_timeout > 0 and not self.member.busy and not self.safe_since_activity
                    and idle_for > self.inactivity_timeout and not self.in_task):
                self.safe_since_activity = self.in_safe_state = True
                self.member.call_safe_state("inactive for %.0f s" % idle_for)
            elif not self.member.busy and not self.safe_since_activity and self.core_lost():
                # SPEC §10 / issue 12: an idle member whose core is gone is safe within 10 s, not
                # after the inactivity timer (a running action finishes first: _goal_ended)
                self.safe_since_activity = self.in_safe_state = True
                self.member.call_safe_state("the core is gone (idle)")
            # an epoch-less core (restarted) is noticed by the register loop

    # ---- actionlib --------------------------------------------------------------------------
    def _goal_started(self):
        self.safe_since_activity = self.in_safe_state = False

    def _goal_ended(self):
        if not self.member.busy and self.core_gone():
            self.safe_since_activity = self.in_safe_state = True
            self.member.call_safe_state("action finished and the core is gone")

    def _on_cost(self, req):
        code, message, cost = self.member.handle_cost(req.json)
        return self._CostResponse(error_code=code, error_message=message, cost=cost)

    def _remote_call(self, agent, action, params, timeout, ctx):
        return self.client.call(agent, action, params, timeout=timeout,
                                cancel_event=ctx.cancel_event if ctx is not None else None)

    def shutdown(self):
        self._stop.set()
        self._register_now.set()
        if self.epoch or self.register_sent:   # a shutdown right after registering must unregister too
            try:
                from rats_msgs.srv import Unregister
                self.rospy.ServiceProxy(names.UNREGISTER, Unregister)(member_id=self.member.id)
            except Exception:
                pass


def main(member_factory, argv=None):
    import rospy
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
