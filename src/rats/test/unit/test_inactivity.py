"""rats.inactivity.Inactivity: when an idle member goes to its safe state (no master)."""
from rats.inactivity import Inactivity


class FakeMember:
    def __init__(self):
        self.busy = False
        self.last_activity = 0.0
        self.safe = []

    def call_safe_state(self, why):
        self.safe.append(why)


def make(timeout=60.0):
    m = FakeMember()
    world = {"t": 0.0, "task": False, "lost": False, "gone": False}
    rule = Inactivity(m, timeout, lambda: world["task"], lambda: world["lost"] or world["gone"],
                      clock=lambda: world["t"])
    return m, world, rule


def test_nothing_to_make_safe_before_the_first_goal():
    m, world, rule = make()
    world["t"], world["lost"] = 1000.0, True
    rule.tick()
    assert m.safe == [] and rule.state() == "idle"


def test_inactivity_after_a_goal_but_never_during_a_task_or_a_goal():
    m, world, rule = make(timeout=60.0)
    rule.goal_started()
    m.last_activity = 10.0
    world["t"] = 69.0
    rule.tick()
    assert m.safe == []
    world["t"], world["task"] = 100.0, True       # a core task involving the member still runs
    rule.tick()
    assert m.safe == []
    world["task"], m.busy = False, True           # a goal runs
    rule.tick()
    assert m.safe == [] and rule.state() == "busy"
    m.busy = False
    rule.tick()
    assert m.safe == ["inactive for 90 s"] and rule.state() == "safe"
    rule.tick()                                    # once per activity
    assert len(m.safe) == 1
    rule.goal_started()
    assert rule.state() == "idle"


def test_zero_timeout_never_folds_but_a_lost_core_does_at_once():
    m, world, rule = make(timeout=0.0)
    rule.goal_started()
    world["t"] = 1e6
    rule.tick()
    assert m.safe == []
    world["lost"] = True
    rule.tick()
    assert m.safe == ["the core is gone (idle)"]


def test_a_goal_that_ends_without_a_core_goes_safe_unless_another_runs():
    m, world, rule = make()
    rule.goal_started()
    rule.goal_ended()
    assert m.safe == []
    world["gone"], m.busy = True, True
    rule.goal_ended()                              # another goal still runs: it finishes first
    assert m.safe == []
    m.busy = False
    rule.goal_ended()
    assert m.safe == ["action finished and the core is gone"] and rule.state() == "safe"


def test_busy_while_the_safe_state_motion_runs_then_safe():
    """A member re-registering after an outage while its fold still runs must not say 'safe'
    (an operator's re-trigger then got BUSY from the arm); a goal during it ends 'safe'."""
    m, world, rule = make(timeout=0.0)
    seen = []
    m.call_safe_state = lambda why: seen.append(rule.state())
    rule.goal_started()
    world["lost"] = True
    rule.tick()
    assert seen == ["busy"] and rule.state() == "safe"

    def goal_meanwhile(why):
        rule.goal_started()
        seen.append(rule.state())
    m.call_safe_state = goal_meanwhile
    world["gone"] = True
    rule.goal_ended()
    assert seen[-1] == "busy" and rule.state() == "idle"


def test_a_safe_state_that_raises_still_ends_busy():
    m, world, rule = make(timeout=0.0)

    def broken(why):
        raise RuntimeError("driver gone")
    m.call_safe_state = broken
    rule.goal_started()
    world["lost"] = True
    try:
        rule.tick()
    except RuntimeError:
        pass
    assert rule.state() == "safe" and not rule.making_safe
