"""rats_lab.robustness without ROS: the scenarios' plans, the safe-state rules, the tally."""
import random

import pytest

import rats_ik
from rats_lab import robustness as R
from rats_lab import scenario
from rats_msgs.error_codes import ErrorCode


def test_task_members_of_the_tidy_up_are_what_its_steps_name():
    with open(scenario.task_file()) as f:
        assert R.task_members(f.read()) == ("dummy", "hawk", "rose")
    assert R.task_members("steps:\n  - handover: {giver: a, receiver: b, variant: give}\n"
                          "  - {agent: c, action: x}\n  - {agent: any, action: y}\n") == ("a", "b", "c")


def test_plans_are_seeded_and_valid():
    for s in R.SCENARIOS:
        a = [R.plan(s, random.Random(7)) for _ in range(3)]
        assert a[0] == a[1] == a[2]
    rng = random.Random(3)
    victims = {R.plan("member", rng)["victim"] for _ in range(200)}
    assert victims == set(R.TASK_MEMBERS)
    for _ in range(50):
        h = R.plan("handover", rng)
        assert (h["victim"], h["step"]) in R.HANDOVER_KILL_STEPS and 0 <= h["delay"] <= 0.5
        c = R.plan("core", rng)
        assert c["victim"] == "rats_core" and 2.0 <= c["delay"] <= 20.0
    with pytest.raises(ValueError):
        R.plan("master", rng)


def test_safe_is_fold_when_empty_candle_when_holding_and_a_still_base():
    fold, candle = list(rats_ik.FOLD), list(rats_ik.CANDLE)
    assert R.robot_safe(fold, fold, candle, holding=False)[0]
    assert not R.robot_safe(candle, fold, candle, holding=False)[0]          # empty in candle: not yet
    assert R.robot_safe(candle, fold, candle, holding=True)[0]
    assert not R.robot_safe(fold, fold, candle, holding=True)[0]             # holding folded: impossible/unsafe
    near = [v + 0.04 for v in fold]
    assert R.robot_safe(near, fold, candle, holding=False)[0]
    assert not R.robot_safe([v + 0.2 for v in fold], fold, candle, holding=False)[0]
    assert not R.robot_safe(fold, fold, candle, holding=False, base_speed=0.05)[0]
    assert R.robot_safe(fold, fold, candle, holding=False, base_speed=0.002)[0]
    assert not R.robot_safe(None, fold, candle, holding=False)[0]


def test_safe_deadlines():
    assert R.safe_due("member", "dummy", "rose", 100.0) == 100.0 + R.SAFE_S
    assert R.safe_due("member", "rose", "rose", 100.0) is None                # dead member: not before it is back
    assert R.safe_due("member", "rose", "rose", 100.0, t_back=130.0) == 130.0 + R.SAFE_S
    assert R.safe_due("core", "rose", "rats_core", 100.0) is None             # still finishing its action
    assert R.safe_due("core", "rose", "rats_core", 100.0, t_idle=125.0) == 125.0 + R.SAFE_S
    assert R.safe_due("core", "dummy", "rats_core", 100.0, t_idle=90.0) == 100.0 + R.SAFE_S


def rep(scenario="member", code=int(ErrorCode.MEMBER_LOST), safe=True, hung="", again=0):
    return {"scenario": scenario, "abort_code": code, "hung": hung, "retrigger_code": again,
            "safe": {"rose": {"ok": safe, "after_s": 3.0, "kill_to_safe_s": 4.0, "kill_to_safe_sim_s": 7.5},
                     "dummy": {"ok": True, "after_s": 1.0}},
            "interventions": [{"what": "restart"}, {"what": "re-trigger"}]}


def test_judge_and_summary():
    assert R.judge(rep())["ok"]
    assert not R.judge(rep(code=int(ErrorCode.HANDOVER_FAILED)))["checks"]["aborted_clearly"]
    assert R.judge(rep(code=int(ErrorCode.ABORTED_BY_CORE)))["ok"]
    assert not R.judge(rep(safe=False))["ok"]
    assert not R.judge(rep(hung="/rose does not answer"))["ok"]
    assert not R.judge(rep(again=23))["ok"]
    assert not R.judge({"scenario": "core", "error": "never started"})["ok"]
    s = R.summarize([rep(), rep(safe=False), rep("core"), rep("handover", again=None)])
    assert s["member"]["reps"] == 2 and s["member"]["safe"] == 1 and s["member"]["ok"] == 1
    assert s["member"]["interventions_mean"] == 2.0 and s["member"]["safe_s_max"] == 3.0
    assert s["handover"]["retrigger_ok"] == 0 and s["core"]["ok"] == 1
    assert s["member"]["kill_to_safe_s_max"] == 4.0 and s["member"]["kill_to_safe_sim_s_max"] == 7.5
    text = R.format_summary(s)
    assert "4.0 s wall after the kill (7.5 s sim" in text
    assert "thesis" in text and "3/4 safe" in text and "restart the core and every member" in text
    assert R.THESIS["interventions"]["core"] == 6
