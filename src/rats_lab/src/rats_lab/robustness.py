"""The thesis' robustness protocol (thesis 7.4, SPEC §9, issue 12 item 1), without ROS: the three
scenarios, what counts as a safe robot, and the tally beside the thesis' figures.

The ROS side (the lab, the kills, the restarts, ground truth) is :mod:`rats_lab.ros_io.robustness`;
``tests/robustness/`` runs one repetition of each scenario, ``bench/robustness.py --reps N`` N.

Scenarios (one repetition each):

* ``member``   — SIGKILL a random member the task file names (tidy_up.yaml: hawk, rose, dummy) at
  a random moment, restart it;
* ``handover`` — SIGKILL the giver or the receiver during the handover's coordination (a random
  one of its member steps), restart it;
* ``core``     — SIGKILL ``rats_core`` mid-task and restart it (never the ROS master).

Every repetition must: end the task with a clear code (MEMBER_LOST or ABORTED_BY_CORE), bring
every robot to a safe state (:func:`robot_safe`) within :data:`SAFE_S` of the moment it was due
(:func:`safe_due`), hang no node, and succeed when the task is triggered again. Interventions are
what a person does: the restart of the killed node and the re-trigger.
"""
import math

from rats_msgs.error_codes import ErrorCode

SAFE_S = 10.0            # s wall: SPEC §10 "safe within 10 s"
SCENARIOS = ("member", "handover", "core")
TASK_MEMBERS = ("hawk", "rose", "dummy")     # the members tasks/tidy_up.yaml names (task_members())
CLEAR_CODES = (int(ErrorCode.MEMBER_LOST), int(ErrorCode.ABORTED_BY_CORE))
FOLD_TOL = 0.05          # rad per joint
CANDLE_TOL = 0.05        # rad per joint
HOLD_DIST = 0.04         # m: the object this close to a tool point is held by it
STILL_SPEED = 0.01       # m/s: Rose's base counts as still below this (ground truth)

# Thesis 7.4: 10 repetitions of each scenario, robots safe every time; recovery = restart what
# was killed + re-trigger (2 interventions); after a core reset every member had to be
# restarted too: the core, its four members (Hawk, Eye, Rose, Dummy) and the re-trigger.
THESIS = {
    "reps": 10,
    "safe": {"member": 10, "handover": 10, "core": 10},
    "interventions": {"member": 2, "handover": 2, "core": 1 + 4 + 1},
    "note": {"member": "restart the member, re-trigger", "handover": "restart the member, re-trigger",
             "core": "restart the core and every member, re-trigger"},
}


# (member, its step) of the give handover during which the handover scenario kills: the
# negotiation's first fact, each side's prepare, the receiver's approach and grip
HANDOVER_KILL_STEPS = (("rose", "arm_base"), ("rose", "handover_prepare"), ("dummy", "handover_prepare"),
                       ("dummy", "handover_approach"), ("dummy", "gripper_close"))


def task_members(task_text):
    """The members a task file names (step agents, handover giver and receiver), sorted."""
    from rats.task import Handover, load_task_text
    out = set()
    for node in load_task_text(task_text).steps():
        if isinstance(node, Handover):
            out |= {node.giver, node.receiver}
        elif node.agent != "any":
            out.add(node.agent)
    return tuple(sorted(out))


def plan(scenario, rng, members=TASK_MEMBERS):
    """What one repetition kills and when (``rng``: random.Random; ``members``: the member
    scenario's candidates, task_members() of the task). Returns a dict:
    ``victim`` (node name), ``trigger`` ("delay": ``delay`` s after the task started;
    "handover_step": when the core starts the handover's ``step`` on ``victim``, plus ``delay`` s)."""
    if scenario == "member":
        return {"scenario": scenario, "victim": rng.choice(sorted(members)), "trigger": "delay",
                "delay": round(rng.uniform(2.0, 20.0), 2)}
    if scenario == "handover":
        victim, step = rng.choice(HANDOVER_KILL_STEPS)
        return {"scenario": scenario, "victim": victim, "trigger": "handover_step", "step": step,
                "delay": round(rng.uniform(0.0, 0.5), 2)}
    if scenario == "core":
        return {"scenario": scenario, "victim": "rats_core", "trigger": "delay",
                "delay": round(rng.uniform(2.0, 20.0), 2)}
    raise ValueError("unknown scenario %r (have %s)" % (scenario, ", ".join(SCENARIOS)))


def robot_safe(q, fold, candle, holding, base_speed=None):
    """SPEC §10 safe states from ground truth: an empty arm folded, an arm holding the object in
    candle; a base (``base_speed`` m/s, None = no base) still. Returns (bool, why)."""
    if q is None:
        return False, "no joint states"
    err_fold = max(abs(a - b) for a, b in zip(q, fold))
    err_candle = max(abs(a - b) for a, b in zip(q, candle))
    if base_speed is not None and not base_speed < STILL_SPEED:
        return False, "base moving at %.3f m/s" % base_speed
    if holding:
        ok = err_candle <= CANDLE_TOL
        return ok, "holding, %.3f rad from candle" % err_candle
    ok = err_fold <= FOLD_TOL
    return ok, "empty, %.3f rad from fold" % err_fold


def safe_due(scenario, robot, victim, t_kill, t_back=None, t_idle=None):
    """When ``robot`` must be safe by (s, same clock as the arguments), or None if unknown yet.

    The killed member's robot: SAFE_S after its member is back (``t_back``: registered again) —
    nothing can command it while its member is dead (the base_guard stops its base). In the core
    scenario a member running an action finishes it first (SPEC §4): SAFE_S after it was first
    seen idle after the kill (``t_idle``). Every other robot: SAFE_S after the kill."""
    if robot == victim:
        return None if t_back is None else t_back + SAFE_S
    if scenario == "core":
        return None if t_idle is None else max(t_kill, t_idle) + SAFE_S
    return t_kill + SAFE_S


def judge(rep):
    """The verdicts of one repetition's record (dict from the lab harness): adds ``checks``
    {aborted_clearly, safe, no_hang, retrigger_ok} and ``ok``; returns the record."""
    safe = rep.get("safe") or {}
    checks = {
        "aborted_clearly": rep.get("abort_code") in CLEAR_CODES,
        "safe": bool(safe) and all(s.get("ok") for s in safe.values()),
        "no_hang": not rep.get("hung"),
        "retrigger_ok": rep.get("retrigger_code") == 0,
    }
    rep["checks"] = checks
    rep["ok"] = all(checks.values())
    return rep


def summarize(reps):
    """Per scenario: repetitions, each check's count, interventions (mean and total)."""
    out = {}
    for s in SCENARIOS:
        rs = [judge(dict(r)) for r in reps if r.get("scenario") == s]
        if not rs:
            continue
        n_int = [len(r.get("interventions") or []) for r in rs]
        out[s] = {"reps": len(rs), "ok": sum(r["ok"] for r in rs),
                  **{k: sum(r["checks"][k] for r in rs) for k in ("aborted_clearly", "safe", "no_hang", "retrigger_ok")},
                  "interventions_mean": sum(n_int) / len(rs), "interventions_total": sum(n_int),
                  "kill_to_safe_s_max": _max_of(rs, "kill_to_safe_s"),
                  "kill_to_safe_sim_s_max": _max_of(rs, "kill_to_safe_sim_s"),
                  "safe_s_max": max((v.get("after_s") for r in rs for v in (r.get("safe") or {}).values()
                                     if v.get("after_s") is not None), default=None)}
    return out


def _max_of(reps, key):
    """The largest per-robot ``safe[robot][key]`` over ``reps`` (None when none has it)."""
    return max((v.get(key) for r in reps for v in (r.get("safe") or {}).values() if v.get(key) is not None),
               default=None)


def format_summary(summary):
    lines = ["robustness (thesis 7.4)       reps  aborted  safe   no hang  re-trigger  interventions  | thesis",
             "-" * 104]
    for s, v in summary.items():
        lines.append("  %-26s %4d  %7d  %4d  %8d  %10d  %13.1f  | %d/%d safe, %d interventions (%s)" % (
            s, v["reps"], v["aborted_clearly"], v["safe"], v["no_hang"], v["retrigger_ok"], v["interventions_mean"],
            THESIS["safe"][s], THESIS["reps"], THESIS["interventions"][s], THESIS["note"][s]))
    tot = sum(v["safe"] for v in summary.values())
    n = sum(v["reps"] for v in summary.values())
    lines.append("  all: %d/%d safe (thesis %d/%d)" % (tot, n, sum(THESIS["safe"].values()), 3 * THESIS["reps"]))
    for s, v in summary.items():
        if v.get("kill_to_safe_s_max") is not None:
            sim = v.get("kill_to_safe_sim_s_max")
            lines.append("  %-9s slowest robot safe %.1f s wall after the kill (%s sim: the motions at 1x)" % (
                s, v["kill_to_safe_s_max"], "?" if sim is None else "%.1f s" % sim))
    return "\n".join(lines)


def planar_speed(p0, p1, dt):
    """m/s between two (x, y) positions ``dt`` s apart (None if dt <= 0)."""
    if dt <= 0:
        return None
    return math.hypot(p1[0] - p0[0], p1[1] - p0[1]) / dt
