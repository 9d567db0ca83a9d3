"""When an idle member goes to its safe state (SPEC §10 "Safe states"; ROS-free).

Private parameter (read by rats.ros_io.member_runtime.MemberRuntime):
  ~inactivity_timeout  s, call safe_state() after this long without goals (0 = never; default 60)
                       an idle member whose core is gone calls it at once (within ~2-6 s of the loss)

Inactivity never calls safe_state() while a core task that involves the member runs; a vanished
core ends that. A running action finishes first: the member goes safe when it ends
(:meth:`Inactivity.goal_ended`).
"""
import time


class Inactivity:
    """The safe-state rule of one member, checked at every heartbeat (:meth:`tick`).

    ``member``: has ``busy``, ``last_activity`` (``clock`` time of its last goal) and
    ``call_safe_state(reason)``; ``in_task()`` and ``core_lost()`` (may ask the master, bounded):
    the member's link to the core (rats.registration.CoreLink)."""

    def __init__(self, member, timeout, in_task, core_lost, clock=time.monotonic):
        self.member = member
        self.timeout = float(timeout)
        self.in_task = in_task
        self.core_lost = core_lost
        self.clock = clock
        self.safe_since_activity = True   # nothing to make safe before the first goal
        self.in_safe_state = False        # safe_state() returned and no goal since (heartbeat "safe")
        self.making_safe = False          # safe_state() runs (its motion): heartbeat "busy"
        self._goals = 0                   # goals started so far

    def state(self):
        """The heartbeat's state: busy | safe | idle. ``busy`` while a goal runs and while the
        safe state's motion runs (its hardware is taken: a goal sent then gets BUSY), ``safe``
        once that motion has ended, until the next goal."""
        if self.member.busy or self.making_safe:
            return "busy"
        return "safe" if self.in_safe_state else "idle"

    def _safe(self, why):
        self.safe_since_activity, self.in_safe_state, self.making_safe = True, False, True
        goals = self._goals
        try:
            self.member.call_safe_state(why)
        finally:
            self.making_safe = False
            self.in_safe_state = self._goals == goals   # a goal that came meanwhile ends "safe"

    def goal_started(self):
        self._goals += 1
        self.safe_since_activity = self.in_safe_state = False

    def goal_ended(self):
        if not self.member.busy and self.core_lost():
            self._safe("action finished and the core is gone")

    def tick(self):
        m = self.member
        idle_for = self.clock() - m.last_activity
        if (self.timeout > 0 and not m.busy and not self.safe_since_activity
                and idle_for > self.timeout and not self.in_task()):
            self._safe("inactive for %.0f s" % idle_for)
        elif not m.busy and not self.safe_since_activity and self.core_lost():
            # SPEC §10 / issue 12: an idle member whose core is gone is safe within 10 s, not
            # after the inactivity timer (a running action finishes first: goal_ended)
            self._safe("the core is gone (idle)")
