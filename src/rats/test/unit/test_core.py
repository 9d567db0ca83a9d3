"""Core logic without ROS: registry, contract-net award, dispatch, member loss → abort + safe."""
import json
import threading
import time

import pytest

from rats import RatsError
from rats.contract_net import award, collect_bids
from rats.core import Core
from rats.memory import DictMemory
from rats_msgs.error_codes import ErrorCode


class Clock:
    def __init__(self):
        self.t = 1000.0

    def __call__(self):
        return self.t


def reg(core, mid, actions):
    code, msg = core.register(mid, {"member_id": mid, "actions": [{"id": a, "description": a} for a in actions],
                                    "pid": 1, "host": "h"})
    assert code == 0, msg


def test_award_picks_cheapest_and_reports_refusals():
    assert award({"rose": 4.0, "dummy": 2.5, "eye": RatsError(ErrorCode.UNREACHABLE, "too far")}) == ("dummy", 2.5)
    assert award({"b": 1.0, "a": 1.0}) == ("a", 1.0)     # deterministic tie-break
    with pytest.raises(RatsError) as e:
        award({"rose": RatsError(ErrorCode.UNREACHABLE, "too far")})
    assert e.value.code == ErrorCode.UNKNOWN_ACTION and "too far" in e.value.message


def test_collect_bids_bounds_slow_bidders():
    def bid(m):
        if m == "slow":
            time.sleep(1.0)
        return {"fast": 3.0, "slow": 1.0}[m]

    t0 = time.monotonic()
    bids = collect_bids(["fast", "slow"], bid, timeout=0.2)
    assert time.monotonic() - t0 < 0.8
    assert bids["fast"] == 3.0 and isinstance(bids["slow"], RatsError)


def test_collect_bids_timeout_bounds_the_whole_round_not_each_bidder():
    # ten silent bidders must cost one timeout, not ten (threads are joined against one deadline)
    silent = ["m%d" % i for i in range(10)]
    t0 = time.monotonic()
    bids = collect_bids(silent, lambda m: time.sleep(5.0), timeout=0.3)
    assert time.monotonic() - t0 < 2.0
    assert all(isinstance(b, RatsError) and b.code == ErrorCode.TIMEOUT for b in bids.values())


def test_contract_net_step_goes_to_cheapest_member():
    sent = []
    costs = {"alpha": 5.0, "beta": 1.5, "gamma": 3.0}
    core = Core(DictMemory(), send=lambda a, act, p, t, c: sent.append((a, act)) or {"by": a},
                bid=lambda m, act, p: costs[m])
    for m in costs:
        reg(core, m, ["sleep"])
    reg(core, "delta", ["other"])
    out = core.run_task_text("task: t\nsteps:\n  - {agent: any, action: sleep, params: {seconds: 1}}\n")
    assert sent == [("beta", "sleep")]
    assert out["result"] == {"by": "beta"}
    assert out["awards"][0]["winner"] == "beta" and set(out["awards"][0]["bids"]) == {"alpha", "beta", "gamma"}


def test_registry_unregister_removes_from_planning():
    core = Core(DictMemory(), send=lambda *a: {}, bid=lambda m, a, p: 1.0)
    reg(core, "alpha", ["echo"])
    reg(core, "beta", ["echo"])
    assert core.candidates("echo") == ["alpha", "beta"]
    assert core.unregister("alpha")[0] == 0
    assert core.candidates("echo") == ["beta"]
    with pytest.raises(RatsError) as e:
        core.load_task("steps:\n  - {agent: alpha, action: echo}\n")
    assert e.value.code == ErrorCode.UNKNOWN_ACTION and "steps[0]" in e.value.message
    with pytest.raises(RatsError) as e:
        core.load_task("steps:\n  - {agent: beta, action: nope}\n")
    assert "no action 'nope'" in e.value.message


def test_registration_validated_and_duplicate_check():
    clock = Clock()
    alive = {"alpha": True}
    core = Core(DictMemory(), clock=clock, node_alive=lambda m: alive.get(m, False))
    assert core.register("alpha", {"member_id": "alpha", "actions": [{"id": "Bad"}]})[0] == ErrorCode.SCHEMA
    assert core.register("alpha", "x")[0] == ErrorCode.SCHEMA
    reg(core, "alpha", ["echo"])
    assert core.register("alpha", {"member_id": "alpha", "check_only": True})[0] == ErrorCode.BUSY
    alive["alpha"] = False                      # crashed: its node no longer answers
    assert core.register("alpha", {"member_id": "alpha", "check_only": True})[0] == 0
    alive["alpha"] = True
    clock.t += 6                                # silent for 6 s: lost, id free again
    assert core.register("alpha", {"member_id": "alpha", "check_only": True})[0] == 0


def test_member_lost_mid_step_aborts_task_and_others_go_safe():
    clock = Clock()
    release = threading.Event()
    safe = []

    def send(agent, action, params, timeout, cancel):
        if action == "safe":
            safe.append(agent)
            return {}
        if agent == "alpha":       # alpha hangs (dead) until canceled
            while not (cancel and cancel.is_set()) and not release.is_set():
                time.sleep(0.01)
            raise RatsError(ErrorCode.ABORTED_BY_CORE, "canceled")
        return {}

    core = Core(DictMemory(), send=send, clock=clock)
    reg(core, "alpha", ["work"])
    reg(core, "beta", ["work"])
    box = {}

    def run():
        try:
            core.run_task_text("steps:\n  - {agent: beta, action: work}\n  - {agent: alpha, action: work}\n"
                               "  - {agent: beta, action: work}\n")
        except RatsError as e:
            box["e"] = e

    t = threading.Thread(target=run)
    t.start()
    time.sleep(0.3)
    core.heartbeat("beta")
    clock.t += 6.0                 # alpha silent for 6 s, beta fresh
    core.heartbeat("beta")
    t.join(5)
    release.set()
    assert not t.is_alive()
    assert box["e"].code == ErrorCode.MEMBER_LOST and "alpha" in box["e"].message
    assert safe == ["beta"]        # the others are told to go safe, not the lost one
    assert core.check_lost() == ["alpha"]


def test_member_dead_before_its_step_connects_is_member_lost_and_others_go_safe():
    # killed while the core still connects to it: the transport error must not hide the loss
    safe = []
    alive = {"alpha": True, "beta": True}

    def send(agent, action, params, timeout, cancel):
        if action == "safe":
            safe.append(agent)
            return {}
        if agent == "alpha":
            alive["alpha"] = False
            raise RatsError(ErrorCode.UNKNOWN_ACTION, "no RATS member serves /alpha/rats (waited 5.0 s)")
        return {}

    core = Core(DictMemory(), send=send, node_alive=lambda m: alive[m])
    reg(core, "alpha", ["work"])
    reg(core, "beta", ["work"])
    with pytest.raises(RatsError) as e:
        core.run_task_text("steps:\n  - {agent: beta, action: work}\n  - {agent: alpha, action: work}\n")
    assert e.value.code == ErrorCode.MEMBER_LOST and "alpha" in e.value.message
    assert safe == ["beta"]


def test_step_failure_is_reported_with_step_name():
    def send(agent, action, params, timeout, cancel):
        raise RatsError(ErrorCode.UNREACHABLE, "too far")

    core = Core(DictMemory(), send=send)
    reg(core, "rose", ["pickup"])
    with pytest.raises(RatsError) as e:
        core.run_task_text("steps:\n  - {name: grab, agent: rose, action: pickup}\n")
    assert e.value.code == ErrorCode.UNREACHABLE
    assert "grab" in e.value.message and "too far" in e.value.message


def test_default_handover_hook_sequences_member_actions_and_logs():
    calls = []
    core = Core(DictMemory(), send=lambda a, act, p, t, c: calls.append((a, act)) or {})
    acts = ["handover_prepare", "handover_approach", "gripper_open", "gripper_close", "handover_retreat"]
    reg(core, "rose", acts)
    reg(core, "dummy", acts)
    out = core.run_task_text("steps:\n  - handover: {giver: rose, receiver: dummy, variant: give}\n")
    assert calls[0] == ("dummy", "handover_prepare") and ("dummy", "gripper_close") in calls
    assert calls.index(("dummy", "gripper_close")) < calls.index(("rose", "gripper_open"))
    assert out["handovers"][0]["variant"] == "give"
    assert core.memory.get("handover/log/0/variant") == "give"


def _working_until_canceled(safe, started):
    """A send(): 'safe' is noted in ``safe``; any other step sets ``started`` and runs until canceled."""
    def send(agent, action, params, timeout, cancel):
        if action == "safe":
            safe.append(agent)
            return {}
        started.set()
        while not cancel.is_set():
            time.sleep(0.01)
        raise RatsError(ErrorCode.ABORTED_BY_CORE, "canceled")
    return send


def _run_in_thread(core, text, box):
    def run():
        try:
            box["result"] = core.run_task_text(text)
        except RatsError as e:
            box["e"] = e
    t = threading.Thread(target=run, daemon=True)
    t.start()
    return t


def test_involved_member_lost_while_another_runs_its_step_aborts_the_task():
    # issue 12 / thesis 7.4: beta dies while alpha works; the task must not carry on without it
    clock = Clock()
    safe, started = [], threading.Event()
    core = Core(DictMemory(), send=_working_until_canceled(safe, started), clock=clock)
    reg(core, "alpha", ["work"])
    reg(core, "beta", ["work"])
    box = {}
    t = _run_in_thread(core, "steps:\n  - {agent: alpha, action: work}\n  - {agent: beta, action: work}\n", box)
    assert started.wait(5.0)
    clock.t += 6.0
    core.heartbeat("alpha")      # alpha fresh, beta silent for 6 s
    assert core.check_lost() == ["beta"]
    t.join(5.0)
    assert not t.is_alive()
    assert box["e"].code == ErrorCode.MEMBER_LOST and "beta" in box["e"].message, box
    assert box["e"].params["lost_member"] == "beta"
    assert safe == ["alpha"]


def test_member_restarted_by_another_process_aborts_its_tasks_and_is_told_to_go_safe():
    safe, started = [], threading.Event()
    core = Core(DictMemory(), send=_working_until_canceled(safe, started))
    reg(core, "alpha", ["work"])
    reg(core, "beta", ["work"])
    box = {}
    t = _run_in_thread(core, "steps:\n  - {agent: alpha, action: work}\n  - {agent: beta, action: work}\n", box)
    assert started.wait(5.0)
    reg(core, "beta", ["work"])            # same process registering again (an epoch change): nothing happens
    time.sleep(0.2)
    assert t.is_alive() and safe == []
    code, msg = core.register("beta", {"member_id": "beta", "actions": [{"id": "work"}], "pid": 2, "host": "h"})
    assert code == 0, msg
    t.join(5.0)
    assert not t.is_alive()
    assert box["e"].code == ErrorCode.MEMBER_LOST and "beta" in box["e"].message and "restarted" in box["e"].message
    deadline = time.monotonic() + 5.0
    while sorted(safe) != ["alpha", "beta"] and time.monotonic() < deadline:
        time.sleep(0.01)
    assert sorted(safe) == ["alpha", "beta"]   # the others by the abort, the restarted one by its registration


def test_registration_carries_the_members_state():
    # a member re-registering after a link outage may still be busy with what the outage left
    # running: the registry must not call it idle (an operator re-triggering then got BUSY)
    core = Core(DictMemory(), send=lambda a, act, p, t, c: {})
    assert core.register("alpha", {"member_id": "alpha", "actions": [], "pid": 1, "state": "busy"})[0] == 0
    assert core.members["alpha"]["state"] == "busy"
    assert core.register("beta", {"member_id": "beta", "pid": 2})[0] == 0
    assert core.members["beta"]["state"] == "idle"
    assert core.register("gamma", {"member_id": "gamma", "state": "asleep"})[0] == ErrorCode.SCHEMA


def test_fresh_registration_after_a_clean_unregister_is_not_a_restart():
    safe = []
    core = Core(DictMemory(), send=lambda a, act, p, t, c: safe.append(a) or {})
    reg(core, "alpha", ["work"])
    assert core.unregister("alpha")[0] == 0
    code, _ = core.register("alpha", {"member_id": "alpha", "actions": [{"id": "work"}], "pid": 7, "host": "h"})
    assert code == 0
    time.sleep(0.2)
    assert safe == []
