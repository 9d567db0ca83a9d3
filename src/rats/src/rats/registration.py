"""A member's link to the core, :class:`CoreLink`: registration, the heartbeat, the core's epoch and
the core tasks that involve the member. Its I/O is injected (``rospy``, ``node_alive``: the
runtime passes rospy and :func:`rats.ros_io.master.node_alive`; the unit tests pass fakes).

Private parameters (read by rats.ros_io.member_runtime.MemberRuntime):
  ~core_timeout        s, the core counts as gone after this long without its heartbeat (5)
  ~heartbeat_period    s, wall time between heartbeats (1)
"""
import json
import threading
import time

from rats_msgs.error_codes import ErrorCode
from rats_msgs.msg import Heartbeat
from rats_msgs.srv import Register, Unregister
from std_msgs.msg import String

from rats import names


class CoreLink:
    """Registration, heartbeat and epoch of one member (create after rospy.init_node, then
    :meth:`start`).

    Registers with the core (again whenever ``/rats_core/epoch`` or the core's heartbeat names a
    new epoch), publishes the member's heartbeat every ``heartbeat_period`` s (wall) with the
    state ``state()`` gives ("busy" | "safe" | "idle") and calls ``on_tick()`` as often in a
    thread of its own (it may block: a ping, a safe-state motion; the beat never waits for it),
    follows the core's heartbeat (``core_alive`` / ``core_lost``) and the core
    tasks that involve the member (``in_task``, from /rats_core/progress). A core that refuses
    the id (BUSY) shuts the node down with ``refused`` set. :meth:`stop` unregisters.

    ``rospy``: the rospy module (publishers, subscribers, services, logging); ``node_alive(node,
    caller_id, timeout)``: whether the master knows the node and it answers (bounded)."""

    def __init__(self, rospy, member, heartbeat_period=names.HEARTBEAT_PERIOD_S, core_timeout=names.LOST_AFTER_S,
                 state=lambda: "idle", on_tick=None, *, node_alive):
        self.rospy = rospy
        self.member = member
        self.heartbeat_period = float(heartbeat_period)
        self.core_timeout = float(core_timeout)
        self.state = state
        self.on_tick = on_tick
        self._node_alive = node_alive
        self.epoch = ""                 # the epoch we are registered under
        self.core_epoch = ""            # the latest epoch seen on /rats_core/epoch
        self.last_core_heartbeat = 0.0  # monotonic: the core's last heartbeat (or ping answered)
        self.last_core_message = 0.0    # monotonic: the core's last heartbeat or epoch message
        self.refused = ""
        self.register_sent = False
        self._stop = threading.Event()
        self._register_now = threading.Event()
        self._Heartbeat = Heartbeat

        self.hb_pub = rospy.Publisher(names.HEARTBEAT, Heartbeat, queue_size=10)
        rospy.Subscriber(names.HEARTBEAT, Heartbeat, self._on_heartbeat, queue_size=50)
        rospy.Subscriber(names.EPOCH, String, self._on_epoch, queue_size=1)
        self.tasks = set()   # core task runs that involve this member (from /rats_core/progress)
        rospy.Subscriber(names.PROGRESS, String, self._on_progress, queue_size=100)
        self._threads = []

    def start(self):
        self._threads = [threading.Thread(target=self._heartbeat_loop, name="rats-heartbeat", daemon=True),
                         threading.Thread(target=self._register_loop, name="rats-register", daemon=True)]
        if self.on_tick is not None:
            self._threads.append(threading.Thread(target=self._tick_loop, name="rats-inactivity", daemon=True))
        for t in self._threads:
            t.start()

    # ---- core presence ----------------------------------------------------------------------
    def core_alive(self):
        return time.monotonic() - self.last_core_heartbeat < self.core_timeout

    def _heard_core(self):
        """A real message of the core (heartbeat, epoch, registration answer) arrived now."""
        self.last_core_heartbeat = self.last_core_message = time.monotonic()

    def core_lost(self):
        """Cheap check for the heartbeat loop: the core was seen, and its heartbeat is older than
        ``~core_timeout`` — or late by half of *the core's* period (names.HEARTBEAT_PERIOD_S, 1 s)
        and its node no longer answers (a killed core is noticed within ~2 s instead of 5). Not
        the member's own ``~heartbeat_period``: rose beats every 0.25 s, so 1.5 of those is less
        than the core's period, every beat pinged the core, and on a loaded machine a ping that
        took longer than 0.5 s sent Rose to her safe state in the middle of a handover (issue 10:
        the arm went to candle while Dummy approached the object in her gripper).

        Silent for ``~core_timeout`` is not proof either: after a link outage the core's heartbeat
        connection resumes only at its next TCP retransmission, seconds after the link is back
        (the multi-host test: Rose re-registered, then went to her safe state at the end of every
        goal of the re-run task for 6 s, and its next step got BUSY). So a late or silent core is
        asked (bounded); one that answers counts as a heartbeat, one that does not is lost.

        The answers count for ``names.PING_GRACE_S`` (60 s) after the core's last real heartbeat
        at most: a core whose node answers but whose heartbeat never comes back (its beat thread
        dead, the topic link broken one way) is lost too. A resumed TCP link retransmits well
        within that."""
        if self.last_core_heartbeat <= 0:
            return False
        now = time.monotonic()
        age = now - self.last_core_heartbeat
        late = 1.5 * max(self.heartbeat_period, names.HEARTBEAT_PERIOD_S)
        if age <= late:
            return False
        if now - self.last_core_message > names.PING_GRACE_S:
            return True
        if self._node_alive(names.CORE_NODE, self.rospy.get_name(), 0.5):
            self.last_core_heartbeat = max(self.last_core_heartbeat, time.monotonic())
            return False
        return True

    def _on_heartbeat(self, msg):
        if msg.member_id == names.CORE_NODE:
            self._heard_core()
            if msg.epoch and msg.epoch != self.epoch:
                self.core_epoch = msg.epoch
                self.tasks.clear()   # a new core runs none of the old core's tasks
                self._register_now.set()

    def _on_epoch(self, msg):
        self.core_epoch = msg.data
        self._heard_core()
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
        if self.tasks and self.core_lost():
            self.tasks.clear()
        return bool(self.tasks)

    # ---- registration and heartbeat -----------------------------------------------------------
    def _register_loop(self):
        rospy = self.rospy
        proxy = rospy.ServiceProxy(names.REGISTER, Register)
        description = self.member.describe()
        first = True
        while not self._stop.is_set() and not rospy.is_shutdown():
            need = not self.epoch or (self.core_epoch and self.core_epoch != self.epoch)
            if need:
                try:
                    rospy.wait_for_service(names.REGISTER, timeout=0.5)
                    self.register_sent = True    # the core may list us before we read its answer
                    # with the state now: a member that re-registers after an outage may still be
                    # busy with what the outage left running (the core would list it idle)
                    payload = json.dumps(dict(description, state=self.state()))
                    resp = proxy(member_id=self.member.id, json=payload)
                    if resp.error_code == 0:
                        self.epoch = resp.epoch
                        self.core_epoch = self.core_epoch or resp.epoch
                        self._heard_core()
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
        """Only the beat: nothing here may block. The safe-state rule (``on_tick``) has its own
        thread (:meth:`_tick_loop`): it pings the core when its heartbeat is late and may move
        the arm to its safe state (a 5 s blink and the motion), and while it ran here the member
        fell silent - the core counted a live Rose lost during a tidy-up on a loaded machine."""
        rospy = self.rospy
        while not self._stop.wait(self.heartbeat_period) and not rospy.is_shutdown():
            try:
                self.hb_pub.publish(self._Heartbeat(stamp=rospy.Time.from_sec(time.time()),
                                                    member_id=self.member.id, epoch=self.epoch, state=self.state()))
            except rospy.ROSException:
                return
            # an epoch-less core (restarted) is noticed by the register loop

    def _tick_loop(self):
        """``on_tick()`` every heartbeat period (wall), beside the heartbeat, never inside it."""
        while not self._stop.wait(self.heartbeat_period) and not self.rospy.is_shutdown():
            try:
                self.on_tick()
            except Exception as e:   # noqa: BLE001 - the rule must keep running; say why it failed
                self.rospy.logerr("%s: inactivity check failed: %s: %s", self.member.id, type(e).__name__, e)

    def stop(self):
        """End the loops; unregister if we registered (or may have: the core may list us)."""
        self._stop.set()
        self._register_now.set()
        if self.epoch or self.register_sent:   # a shutdown right after registering must unregister too
            try:
                self.rospy.ServiceProxy(names.UNREGISTER, Unregister)(member_id=self.member.id)
            except Exception:
                pass
