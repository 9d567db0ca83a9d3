"""rats.registration.CoreLink without a master: a fake rospy records what the link publishes.

The heartbeat is what tells the core that a member is alive; nothing the member does beside it
may hold it up. The safe-state rule (``on_tick``: it pings the core when the core's heartbeat is
late and may move the arm to its safe state) blocked the beat while it ran, and a live Rose was
counted lost (MEMBER_LOST) in the middle of a tidy-up on a loaded machine.
"""
import threading
import time

from rats import names
from rats.registration import CoreLink


class FakeRospy:
    class ROSException(Exception):
        pass

    class ServiceException(Exception):
        pass

    class Time:
        @staticmethod
        def from_sec(t):
            return t

    def __init__(self):
        self.published = []        # (monotonic time, message)
        self.lock = threading.Lock()
        self.errors = []
        rospy = self

        class Publisher:
            def __init__(self, topic, cls, queue_size=None):
                self.topic = topic

            def publish(self, msg):
                with rospy.lock:
                    rospy.published.append((time.monotonic(), msg))

        self.Publisher = Publisher

    def Subscriber(self, *a, **kw):
        return None

    def ServiceProxy(self, *a, **kw):
        return lambda **kw: None

    def wait_for_service(self, name, timeout=None):
        time.sleep(timeout or 0.0)
        raise self.ROSException("no core in this test")

    def is_shutdown(self):
        return False

    def get_name(self):
        return "/test_member"

    def loginfo(self, *a):
        pass

    logwarn = logfatal = loginfo

    def logerr(self, fmt, *a):
        self.errors.append(fmt % a)

    def beats(self, after=0.0):
        with self.lock:
            return [t for t, m in self.published if t > after]


class FakeMember:
    id = "tester"

    def describe(self):
        return {"member_id": self.id, "actions": [], "tasks": []}


def never_alive(name, caller, timeout):
    return False


def wait_for(pred, timeout=10.0):
    deadline = time.monotonic() + timeout
    while not pred() and time.monotonic() < deadline:
        time.sleep(0.01)
    return pred()


def test_the_heartbeat_goes_on_while_the_safe_state_rule_blocks():
    rospy = FakeRospy()
    release, ticking = threading.Event(), threading.Event()
    ticks = []

    def slow_tick():                     # a safe-state motion: seconds in on_tick
        ticks.append(time.monotonic())
        ticking.set()
        release.wait(30.0)

    link = CoreLink(rospy, FakeMember(), heartbeat_period=0.05, state=lambda: "idle", on_tick=slow_tick,
                    node_alive=never_alive)
    link.start()
    try:
        assert ticking.wait(10.0), "on_tick never ran"
        t_block = time.monotonic()
        # ten beats while on_tick is still blocked (bounded by a generous wall limit, not timed)
        assert wait_for(lambda: len(rospy.beats(t_block)) >= 10, 20.0), rospy.beats(t_block)
        assert not release.is_set() and len(ticks) == 1
        release.set()
        assert wait_for(lambda: len(ticks) >= 2, 10.0), "on_tick did not run again after it returned"
    finally:
        release.set()
        link._stop.set()
    assert all(m.member_id == "tester" and m.state == "idle" for _, m in rospy.published)


def test_a_failing_safe_state_rule_is_logged_and_keeps_running():
    rospy = FakeRospy()
    calls = []

    def bad_tick():
        calls.append(1)
        raise ValueError("boom")

    link = CoreLink(rospy, FakeMember(), heartbeat_period=0.02, on_tick=bad_tick, node_alive=never_alive)
    link.start()
    try:
        assert wait_for(lambda: len(calls) >= 3), calls
        assert wait_for(lambda: len(rospy.beats()) >= 3)
    finally:
        link._stop.set()
    assert any("boom" in e for e in rospy.errors), rospy.errors


def test_a_late_or_silent_core_is_lost_only_when_it_does_not_answer():
    """After a link outage the core's heartbeat connection resumes only at its next TCP
    retransmission: a core that answers a ping is there (and counts as a heartbeat), one that
    does not is lost - late (> 1.5 s) or silent (> core_timeout) alike."""
    answers, pinged = {"core": True}, []

    def node_alive(name, caller, timeout):
        pinged.append((name, timeout))
        return answers["core"]
    link = CoreLink(FakeRospy(), FakeMember(), heartbeat_period=0.25, core_timeout=5.0, node_alive=node_alive)
    assert not link.core_lost() and pinged == []          # never seen: not lost, nothing asked
    link.last_core_heartbeat = link.last_core_message = time.monotonic() - 1.0
    assert not link.core_lost() and pinged == []          # on time: nothing asked
    link.last_core_heartbeat = link.last_core_message = time.monotonic() - 12.0  # silent 12 s, answers
    assert not link.core_lost() and pinged == [("rats_core", 0.5)]
    assert time.monotonic() - link.last_core_heartbeat < 1.0   # the answer counts as a beat
    assert not link.core_lost() and len(pinged) == 1        # so the next check asks nothing
    answers["core"] = False
    link.last_core_heartbeat = time.monotonic() - 2.0       # late and no answer
    assert link.core_lost()
    link.last_core_heartbeat = time.monotonic() - 12.0      # silent and no answer
    assert link.core_lost()


def test_answered_pings_count_for_a_bounded_time_only():
    """A core whose node answers but whose heartbeat never comes back (beat thread dead, link
    broken one way) is lost after names.PING_GRACE_S since its last real message."""
    pinged = []
    link = CoreLink(FakeRospy(), FakeMember(), heartbeat_period=0.25, core_timeout=5.0,
                    node_alive=lambda name, caller, timeout: pinged.append(name) or True)
    now = time.monotonic()
    link.last_core_message = now - (names.PING_GRACE_S - 5.0)
    link.last_core_heartbeat = now - 3.0
    assert not link.core_lost() and len(pinged) == 1       # within the grace: the answer counts
    link.last_core_message = now - (names.PING_GRACE_S + 1.0)
    link.last_core_heartbeat = now - 3.0
    assert link.core_lost() and len(pinged) == 1           # past it: lost, not even asked
    link._on_heartbeat(type("Hb", (), {"member_id": names.CORE_NODE, "epoch": ""})())
    assert not link.core_lost()                             # a real beat: there again
