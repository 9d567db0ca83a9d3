"""The tidy-up scenario driver (SPEC §1): what `make demo`, the tidy-up rostest and the system
test run. ROS-free: the core client, the memory, the clocks and the ground truth are injected.

It talks to the lab only the way a person at the console would: it waits until the core and
the members are registered, writes the object's data (colour range, box size) and its put-away
target (lab.yaml ``object.target {xy, yaw}`` → memory ``objects/<n>/target {frame, x, y, yaw}``)
into the global memory — step 1 of the use case — and the handover variant to ``scenario/variant``
when one is asked for, then runs ``tasks/tidy_up.yaml`` through ``/rats_core``. The report has one
row per task step (with its wall time) and ``metrics`` (the system test's columns, see
:func:`metrics`). Ground truth is read only for the report (γ and the final error), never by a
RATS node.
"""
import json
import math
import os
import re
import time

import rospkg
import yaml

TASK = "tidy_up.yaml"  # in rats_lab's share directory, tasks/
HAWK_GOAL_M = 0.05   # SPEC §1: Hawk's rough global position, 5 cm
EYE_GOAL_M = 0.005   # SPEC §1: Eye's precise local position, 5 mm
PLACE_GOAL_M = 0.02  # the tidy-up rostest: the object on the table within 2 cm of its target
VARIANTS = ("give", "take", "rendezvous")
K_EXPECTED = {"give": 4, "take": 5, "rendezvous": 5}   # SPEC §8
MEMBERS = ("hawk", "eye", "rose", "dummy", "signal_light")

# the task file's steps that belong to each failure class when they fail with a code that is not
# already a class code (SPEC §9: 1 = pickup aborted, incl. finding and reaching the object;
# 2 = negotiation exceeded; 3 = wrong handover, and the object not put away after it)
CLASS_CODES = {21: "fail1", 22: "fail2", 23: "fail3"}
STEP_CLASSES = {"find": "fail1", "drive": "fail1", "pickup": "fail1", "handover": "fail3", "place": "fail3"}


def task_file():
    """tasks/tidy_up.yaml in rats_lab's share directory (source, devel or install space)."""
    return os.path.join(rospkg.RosPack().get_path("rats_lab"), "tasks", TASK)


def object_data(lab_config):
    """The memory entry (colour, size) of the lab description's object, and its name."""
    obj = lab_config["object"]
    return obj.get("name", "eraser"), {
        "color": {"hsv_min": [float(v) for v in obj["hsv_min"]], "hsv_max": [float(v) for v in obj["hsv_max"]]},
        "size": [float(v) for v in obj["size"]],
    }


def object_target(lab_config):
    """lab.yaml ``object.target {xy: [x, y], yaw}`` as the memory entry ``{frame, x, y, yaw}`` (map)."""
    t = (lab_config.get("object") or {}).get("target")
    if not isinstance(t, dict) or len(t.get("xy") or []) != 2:
        raise ValueError("lab description: object.target {xy: [x, y], yaw} is missing")
    x, y, yaw = float(t["xy"][0]), float(t["xy"][1]), float(t.get("yaw", 0.0))
    if not all(math.isfinite(v) for v in (x, y, yaw)):
        raise ValueError("lab description: object.target must be finite, not %r" % (t,))
    return {"frame": "map", "x": x, "y": y, "yaw": yaw}


def failure_class(error_code, step=""):
    """"ok" | "fail1" | "fail2" | "fail3" (SPEC §9) of a tidy-up that ended with ``error_code``
    in ``step`` (a step name of tasks/tidy_up.yaml, or the core's error message naming it).
    PICKUP_FAILED, NEGOTIATION_FAILED and HANDOVER_FAILED are their classes wherever they
    happen; any other failure is classed by its step (finding, driving to or picking up the
    object: 1; the handover and the place after it: 3); None when the step is unknown."""
    code = int(error_code or 0)
    if code == 0:
        return "ok"
    if code in CLASS_CODES:
        return CLASS_CODES[code]
    name = step_name(step)
    return STEP_CLASSES.get(name)


def step_name(step):
    """The step's name from a name or from the core's error message ("steps[3] (pickup: rose/pickup): ...")."""
    s = str(step or "")
    m = re.search(r"\((\w+): ", s)
    if m:
        return m.group(1)
    m = re.search(r"steps\[\d+\](?:\.\w+)? \((\w+)\)", s)
    if m:
        return m.group(1)
    return s.strip()


def wait_for_members(client, members, timeout, sleep=time.sleep):
    """Block (wall time) until the core answers and every id in ``members`` is registered.

    Returns the registry dict; raises TimeoutError naming who is missing."""
    deadline = time.monotonic() + timeout
    registry, missing = {}, list(members)
    while time.monotonic() < deadline:
        try:
            registry = client.call("rats_core", "members", {}, timeout=5.0)["members"]
            missing = [m for m in members if m not in registry]
            if not missing:
                return registry
        except Exception:  # the core is not up yet: keep waiting within the bound
            pass
        sleep(0.5)
    raise TimeoutError("after %.0f s still not registered with /rats_core: %s" % (timeout, ", ".join(missing)))


def memory_or_none(memory, path):
    try:
        return memory.get(path)
    except Exception:
        return None


def planar_error(xyz, truth_xy):
    return math.hypot(xyz[0] - truth_xy[0], xyz[1] - truth_xy[1])


# ---- the task's steps and their times ------------------------------------------------------------
def task_steps(task_text):
    """[(name, agent, action)] of the task file's top-level steps ("handover" for a handover)."""
    data = yaml.safe_load(task_text)
    out = []
    for i, s in enumerate(data.get("steps") or []):
        if "handover" in s:
            out.append((s.get("name") or "handover", "core", "handover"))
        else:
            out.append((s.get("name") or "step%d" % i, s.get("agent"), s.get("action")))
    return out


class StepClock:
    """Feedback of the core's run_task → when each member step started and ended (wall s since
    the task started). The core reports "step <agent>/<action> started/done" for every step it
    dispatches, the handover's member actions included."""

    def __init__(self, clock=time.monotonic):
        self.clock = clock
        self.t0 = clock()
        self.events = []     # (t, "started" | "done", agent, action)

    def __call__(self, feedback):
        p = (feedback or {}).get("params", feedback) or {}
        msg = str(p.get("message", ""))
        m = re.match(r"step (\S+)/(\S+) (started|done)$", msg)
        if m:
            self.events.append((round(self.clock() - self.t0, 3), m.group(3), m.group(1), m.group(2)))

    def times(self, steps, t_end):
        """{name: (t_start, t_end)} for the top-level steps, in order: a member step from its
        "started" to its "done" event; the handover from the previous step's end to the next
        step's start. Steps that never started are absent."""
        out, i, ev = {}, 0, self.events
        pending = None          # a handover waiting for the next step's start
        last_end = 0.0
        for name, agent, action in steps:
            if action == "handover":
                pending = (name, last_end)
                continue
            j = next((k for k in range(i, len(ev)) if ev[k][1] == "started" and ev[k][2:] == (agent, action)), None)
            if j is None:
                break
            if pending:
                out[pending[0]] = (pending[1], ev[j][0])
                pending = None
            k = next((k for k in range(j + 1, len(ev)) if ev[k][1] == "done" and ev[k][2:] == (agent, action)), None)
            out[name] = (ev[j][0], ev[k][0] if k is not None else t_end)
            last_end = out[name][1]
            i = (k if k is not None else j) + 1
        if pending and i < len(ev) + 1 and any(e[0] >= pending[1] for e in ev[i:]):
            out[pending[0]] = (pending[1], t_end)
        return out


# ---- the run -------------------------------------------------------------------------------------
def run(lab_config, client, memory, ground_truth=None, members=MEMBERS, timeout=600.0, log=print,
        variant=None, object_truth=None, paths=None, sim_time=None, clock=time.monotonic):
    """Run the tidy-up; returns the report dict: ``ok``, ``steps`` (rows), ``metrics``, ``plot``.

    ``client``: a rats.ros_io.client.RatsClient; ``memory``: rats.ros_io.memory_client.CoreMemory;
    ``ground_truth``: optional callable → the object's true (x, y) in map (report only);
    ``object_truth``: optional callable → its true (x, y, z, yaw) (report only; the final error);
    ``variant``: give | take | rendezvous written to ``scenario/variant`` (None: the task file's);
    ``paths``: optional callable → {"rose_true": [[t, x, y]...], "rose_estimate": [...]} for the
    picture; ``sim_time``: optional callable → sim seconds."""
    if variant is not None and variant not in VARIANTS:
        raise ValueError("variant must be one of %s, not %r" % (", ".join(VARIANTS), variant))
    report = {"ok": False, "steps": [], "metrics": None, "plot": {}}
    t0 = clock()
    registry = wait_for_members(client, members, timeout)
    log("[tidy_up] core up, members registered: %s (%.1f s)" % (", ".join(sorted(registry)), clock() - t0))

    name, data = object_data(lab_config)
    target = object_target(lab_config)
    path = "objects/%s" % name
    # a system run starts from an empty memory for what it writes (SPEC §10)
    for prefix in (path, "scenario"):
        for p in memory.list(prefix):
            memory.delete(p)
    memory.set(path + "/color", data["color"])
    memory.set(path + "/size", data["size"])
    memory.set(path + "/target", target)
    if variant is not None:
        memory.set("scenario/variant", variant)
    truth0 = _call(ground_truth)
    report["steps"].append({"step": "object", "ok": True, "t_s": 0.0,
                            "detail": "%s: hsv %s..%s, size %s, target (%.3f, %.3f) yaw %.2f; variant %s" % (
                                path, data["color"]["hsv_min"], data["color"]["hsv_max"], data["size"], target["x"],
                                target["y"], target["yaw"], variant or "task file's")})

    with open(task_file()) as f:
        task_text = f.read()
    steps = task_steps(task_text)
    stepclock = StepClock(clock)
    sim0 = _call(sim_time)
    error_code, error_message, result = 0, "", {}
    try:
        result = client.call("rats_core", "run_task", {"task": task_text}, timeout=timeout, feedback_cb=stepclock)
    except Exception as e:  # RatsError carries code and message
        error_code, error_message = int(getattr(e, "code", 11) or 11), getattr(e, "message", str(e))
        result = getattr(e, "params", None) or {}
    t_task = clock() - stepclock.t0
    sim1 = _call(sim_time)
    log("[tidy_up] task %s in %.1f s: %s" % (yaml.safe_load(task_text).get("task"), t_task,
                                           "ok" if not error_code else "error %d: %s" % (error_code, error_message)))

    found = memory_or_none(memory, "scenario/hawk_result")
    facts = {
        "hawk": (found or {}).get("position"),
        "drive": memory_or_none(memory, "scenario/drive_result"),
        "pickup": memory_or_none(memory, "scenario/pickup_result"),
        "place": memory_or_none(memory, "scenario/place_result"),
        "handover": last_handover(result, memory),
        "eye": memory_or_none(memory, path + "/local_position"),
    }
    truth1 = _call(object_truth)
    times = stepclock.times(steps, t_task)
    failed = failed_step(steps, times, error_code, error_message)
    report["metrics"] = metrics(facts, error_code, error_message, truth0, truth1, target, t_task,
                                None if sim0 is None or sim1 is None else sim1 - sim0,
                                variant or (facts["handover"] or {}).get("variant") or "give", failed)
    report["steps"] = report["steps"][:1] + step_rows(steps, times, failed, facts, error_code, error_message, truth0,
                                                        report["metrics"])
    report["steps"].append(truth_row(report["metrics"], target, (lab_config.get("table") or {}).get("height"),
                                     data["size"][2]))
    # honest: the task succeeded and, where ground truth is known, the object is where it belongs
    report["ok"] = error_code == 0 and all(s["ok"] is not False for s in report["steps"])
    report["task_result"] = result
    report["plot"] = plot_data(lab_config, facts, truth0, truth1, target, _call(paths) or {})
    return report


def _call(fn):
    if fn is None:
        return None
    try:
        return fn()
    except Exception:   # a report source that fails leaves its value None
        return None


def last_handover(result, memory):
    """The handover's log: the task result's, else the error's, else the newest in memory."""
    hs = (result or {}).get("handovers") or []
    if hs:
        return hs[-1]
    if isinstance(result, dict) and isinstance(result.get("handover"), dict):
        return result["handover"]
    logs = memory_or_none(memory, "handover/log")
    if isinstance(logs, dict) and logs:
        try:
            return logs[max(logs, key=int)]
        except ValueError:
            return None
    return None


def metrics(facts, error_code, error_message, truth0, truth1, target, t_s, t_sim_s, variant, step=""):
    """The system test's columns (SPEC §9; values missing → None):
    variant, result (ok | fail1 | fail2 | fail3), error_code, error_message, gamma_m (Hawk's
    planar error vs truth), eta [dx, dy] (the drive to the object: odometry − estimate),
    k_pickup (pickup attempts), j (negotiation rounds), k (handover coordination messages),
    iota_m, t_s (task wall time), t_sim_s, t_parts (the handover's), final_error_m (the
    object's true xy vs its target), final_z_m (its true height). ``step``: the step the task
    failed in (its class when the code is not a class code; unknown → 1)."""
    hawk, drive, pickup, ho = facts.get("hawk"), facts.get("drive"), facts.get("pickup"), facts.get("handover") or {}
    gamma = planar_error(hawk["xyz"], truth0) if hawk and truth0 else None
    final = math.hypot(truth1[0] - target["x"], truth1[1] - target["y"]) if truth1 and target else None
    k_pickup = (pickup or {}).get("attempts")
    if k_pickup is None and error_code == 21:
        m = re.search(r"after (\d+) attempt", error_message or "")
        k_pickup = int(m.group(1)) if m else None
    return {
        "variant": ho.get("variant") or variant,
        "result": failure_class(error_code, step or error_message) or "fail1",
        "error_code": int(error_code),
        "error_message": error_message or "",
        "gamma_m": None if gamma is None else round(gamma, 4),
        "eta": (drive or {}).get("odom_error"),
        "k_pickup": k_pickup,
        "j": ho.get("j"),
        "k": ho.get("k"),
        "iota_m": ho.get("iota"),
        "t_s": round(float(t_s), 2),
        "t_sim_s": None if t_sim_s is None else round(float(t_sim_s), 2),
        "t_parts": ho.get("t_parts"),
        "final_error_m": None if final is None else round(final, 4),
        "final_z_m": None if not truth1 else round(float(truth1[2]), 4),
    }


def failed_step(steps, times, error_code, error_message):
    """The name of the step a failed task ended in (None when it succeeded): the one the core's
    error message names, else the last step that started, else the first."""
    if not error_code:
        return None
    names = [n for n, _, _ in steps]
    name = step_name(error_message)
    if name in names:
        return name
    started = [n for n in names if n in times]
    return started[-1] if started else (names[0] if names else None)


def step_rows(steps, times, failed_name, facts, error_code, error_message, truth0, mx):
    """One report row per task step, in order: ok True before the failed step, False for it, None
    (not run) after it; its wall time; a detail."""
    names = [n for n, _, _ in steps]
    failed = names.index(failed_name) if failed_name in names else len(names)
    rows = []
    for i, (name, agent, action) in enumerate(steps):
        t = times.get(name)
        row = {"step": name, "agent": agent, "action": action, "t_s": None if t is None else round(t[1] - t[0], 2)}
        if i < failed:
            row.update(ok=True, detail=detail(name, facts, truth0, mx))
        elif i == failed:
            row.update(ok=False, detail="error %d: %s" % (error_code, error_message))
        else:
            row.update(ok=None, detail="not run")
        rows.append(row)
    return rows


def truth_row(mx, target, table_top, object_h):
    """The report's last row: the object's final pose from ground truth vs its target (report only)."""
    if mx.get("final_error_m") is None:
        return {"step": "truth", "agent": "lab_sim", "action": "ground_truth", "t_s": None, "ok": None,
                "detail": "no ground truth"}
    on_table = table_top is None or abs(mx["final_z_m"] - (table_top + object_h / 2)) < 0.01
    ok = on_table and mx["final_error_m"] <= PLACE_GOAL_M
    return {"step": "truth", "agent": "lab_sim", "action": "ground_truth", "t_s": None, "ok": ok,
            "detail": "object %.1f cm from its target (%.3f, %.3f), z %.3f m (%s; goal %.0f cm)" % (
                100 * mx["final_error_m"], target["x"], target["y"], mx["final_z_m"],
                "on the table" if on_table else "NOT on the table", 100 * PLACE_GOAL_M)}


def detail(name, facts, truth0, mx):
    if name == "find" and facts.get("hawk"):
        p = facts["hawk"]["xyz"]
        s = "xy (%.3f, %.3f)" % (p[0], p[1])
        if truth0:
            s += " vs truth (%.3f, %.3f): gamma %.1f cm (goal %.0f cm)" % (truth0[0], truth0[1], 100 * mx["gamma_m"],
                                                                       100 * HAWK_GOAL_M)
        return s
    if name == "drive" and facts.get("drive"):
        d = facts["drive"]
        return "to (%.3f, %.3f) in %d move(s), %.2f m; eta (odometry - estimate) (%.1f, %.1f) cm" % (
            d["x"], d["y"], d.get("moves", 0), d.get("distance", 0.0), 100 * d["odom_error"][0], 100 * d["odom_error"][1])
    if name == "pickup" and facts.get("pickup"):
        s = "held by %s after %s attempt(s)" % (facts["pickup"].get("held_by"), facts["pickup"].get("attempts"))
        eye = facts.get("eye")
        if eye:
            s += "; Eye %s (%.4f, %.4f, %.4f) yaw %.1f deg" % ((eye.get("frame"),) + tuple(eye["xyz"]) +
                                                               (math.degrees(eye.get("yaw", 0.0)),))
        return s
    if name == "handover" and facts.get("handover"):
        h = facts["handover"]
        return "%s %s -> %s: k %s, j %s, iota %s mm, t %.1f s" % (
            h.get("variant"), h.get("giver"), h.get("receiver"), h.get("k"), h.get("j"),
            "?" if h.get("iota") is None else "%.2f" % (1000 * h["iota"]), h.get("t", 0.0))
    if name == "place" and facts.get("place"):
        p = facts["place"]
        s = "at (%.3f, %.3f) yaw %.2f (its own estimate)" % (p["xyz"][0], p["xyz"][1], p.get("yaw", 0.0))
        if mx.get("final_error_m") is not None:
            s += "; truth %.1f cm from the target (goal %.0f cm)" % (100 * mx["final_error_m"], 100 * PLACE_GOAL_M)
        return s
    return ""


def plot_data(lab_config, facts, truth0, truth1, target, paths):
    """What the report picture draws (JSON): the room, the table, Dummy's base, Rose's planned
    and true / estimated paths, Hawk's estimate and the truth, the negotiation's proposals, the
    handover point, the object's final pose and its target."""
    room = lab_config.get("room", {})
    table = lab_config.get("table", {})
    rose = (lab_config.get("robots") or {}).get("rose", {}).get("base", {})
    dummy = (lab_config.get("robots") or {}).get("dummy", {}).get("arm_base", {})
    ho = facts.get("handover") or {}
    neg = ho.get("negotiation") or {}
    drive = facts.get("drive") or {}
    planned = [list(rose.get("xyz", [0, 0])[:2])] if rose else []
    planned += [list(p) for p in drive.get("legs") or []]
    rounds = neg.get("rounds") or []
    return {
        "room": list(room.get("size", [5.0, 4.0])),
        "table": {"center": list(table.get("center", [0, 0])), "size": list(table.get("size", [0, 0]))} if table else None,
        "dummy_base": list(dummy.get("xyz", [])[:2]) or None,
        "rose_start": list(rose.get("xyz", [])[:2]) or None,
        "rose_planned": planned,
        "rose_true": paths.get("rose_true") or [],
        "rose_estimate": paths.get("rose_estimate") or [],
        "object_true": paths.get("object_true") or [],
        "hawk_xy": list(facts["hawk"]["xyz"][:2]) if facts.get("hawk") else None,
        "object_truth_start": list(truth0[:2]) if truth0 else None,
        "negotiation": [{"round": r.get("round"), "mobile_xy": r.get("mobile_xy"), "accept": r.get("accept"),
                         "proposal": (r.get("proposal") or {}).get("xyz")} for r in rounds],
        "handover_point": neg.get("point"),
        "object_final": None if not truth1 else [round(float(v), 4) for v in truth1],
        "target": [target["x"], target["y"], target["yaw"]] if target else None,
    }


def format_report(report):
    mx = report.get("metrics") or {}
    lines = ["", "RATS tidy-up scenario"]
    for s in report["steps"]:
        mark = {True: "ok  ", False: "FAIL", None: "skip"}[s["ok"]]
        t = "" if s.get("t_s") is None else "%6.1f s" % s["t_s"]
        lines.append("  [%s] %-9s %-8s %s" % (mark, s["step"], t, s["detail"]))
    if mx:
        def f(v, scale=1.0, fmt="%.1f"):
            return "-" if v is None else fmt % (scale * v)
        lines.append("  variant %s: k %s, j %s, iota %s mm, k_pickup %s, gamma %s cm, eta %s cm, final error %s cm"
                     % (mx["variant"], mx["k"], mx["j"], f(mx["iota_m"], 1000, "%.2f"), mx["k_pickup"],
                        f(mx["gamma_m"], 100), "-" if not mx["eta"] else "(%.1f, %.1f)" % tuple(100 * v for v in mx["eta"]),
                        f(mx["final_error_m"], 100)))
        lines.append("  task %.1f s wall%s" % (mx["t_s"], "" if mx["t_sim_s"] is None else ", %.1f s sim" % mx["t_sim_s"]))
    lines.append("result: %s" % ("SUCCESS" if report["ok"] else "FAILURE (%s)" % mx.get("result", "?")))
    return "\n".join(lines)


def to_json(report):
    return json.dumps(report, indent=2, sort_keys=True, default=str)
