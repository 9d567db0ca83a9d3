"""The thesis' robustness protocol (thesis 7.4, issue 12 item 1) on the tidy-up, one repetition of
each scenario on one lab (pytest, its own master): SIGKILL a random member mid-task and restart
it; SIGKILL a member during the handover's coordination and restart it; SIGKILL rats_core and
restart it (never the master). Each repetition must end the task with MEMBER_LOST or
ABORTED_BY_CORE, bring both robots to a safe state (ground truth: folded, or candle while holding;
Rose's base still) within 10 s of when it was due (rats_lab.robustness.safe_due), hang no node,
and succeed when re-triggered once after the scene reset: 2 interventions (restart, re-trigger),
counted honestly - a re-trigger that fails is a failed repetition, never a third try.

bench/robustness.py runs the same with --reps N and prints the tally beside the thesis'.
RATS_ROBUSTNESS_SEED picks the victims and moments (default 1); the task is rats_lab's
tasks/tidy_up.yaml; lab_sim runs at up to 2x real time (RTF). Each re-trigger is also checked as
src/rats_lab/test/manual/tidy_up.test checks its tidy-up (object within 2 cm of its target, k) -
which is why that suite no longer runs in make test. The killed task hands over by give, the
re-triggers by take, rendezvous and give: each variant's whole tidy-up runs once in make test.
"""
import json
import os
import random

import pytest

SEED = int(os.environ.get("RATS_ROBUSTNESS_SEED", "1"))
RTF = 2.0   # lab_sim's real_time_factor, as the rats_youbot lab suites: motions on sim time, deadlines on wall

# rospy's sim-time clock in this process calls a deprecated Condition.notifyAll at every /clock
# tick: ~27 000 warnings a run for pytest to record
pytestmark = pytest.mark.filterwarnings("ignore:notifyAll:DeprecationWarning")


@pytest.fixture(scope="module")
def lab():
    from rats_lab.ros_io.robustness import RobustnessLab
    lab = RobustnessLab(seed=SEED, real_time_factor=RTF)
    try:
        lab.start()
        yield lab
    finally:
        lab.close()


@pytest.fixture(scope="module")
def members():
    from rats_lab import robustness as R
    from rats_lab import scenario
    with open(scenario.task_file()) as f:
        return R.task_members(f.read())


# the re-triggers cycle the handover variants, so make test runs each variant's whole tidy-up once
# (the killed task is always give: the handover kill plans name give's coordination steps)
RETRIGGER_VARIANT = {"member": "take", "handover": "rendezvous", "core": "give"}


@pytest.mark.parametrize("scenario", ["member", "handover", "core"])
@pytest.mark.timeout(900)
def test_kill_abort_safe_retrigger(lab, members, scenario):
    from rats_lab import robustness as R
    from rats_lab import scenario as scenario_mod
    plan = R.plan(scenario, random.Random("%d-%s" % (SEED, scenario)), members)
    rec = R.judge(lab.repetition(plan, variant="give", retrigger_variant=RETRIGGER_VARIANT[scenario]))
    text = json.dumps(rec, indent=1, default=str)
    print(text)
    assert "error" not in rec, text
    assert rec["checks"]["aborted_clearly"], "the task did not abort with MEMBER_LOST/ABORTED_BY_CORE:\n" + text
    assert rec["checks"]["safe"], "a robot did not reach its safe state within %.0f s:\n%s" % (R.SAFE_S, text)
    assert rec["checks"]["no_hang"], "a node hangs:\n" + text
    assert rec["checks"]["retrigger_ok"], "the re-triggered task failed:\n" + text
    # what tidy_up.test asserts of a tidy-up, for each re-trigger (noise on): ground truth has the
    # object on Dummy's table within 2 cm of its target, the handover's k is its variant's
    mx = rec["retrigger_metrics"] or {}
    assert mx.get("result") == "ok", text
    assert mx.get("final_error_m") is not None, "no ground truth of the object:\n" + text
    assert mx["final_error_m"] <= scenario_mod.PLACE_GOAL_M, text
    assert mx.get("variant") == RETRIGGER_VARIANT[scenario], text
    assert mx.get("k") == scenario_mod.K_EXPECTED[mx.get("variant")], text
    # and what handover_lab asserted of its give (which it no longer repeats): the receiver's grasp
    # within 1 cm of the giver's (iota)
    assert mx.get("iota_m") is not None and mx["iota_m"] < 0.01, text
    whats = [i["what"] for i in rec["interventions"]]
    assert whats == ["restart", "re-trigger"], whats
