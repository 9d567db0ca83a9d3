"""The tidy-up scenario driver: what `make demo` runs and the system smoke test checks.

It talks to the lab only the way a person at the console would: it waits until the core and
the members are registered, writes the object's data (colour range, box size, from the lab
description) into the global memory — step 1 of the use case — and runs the task file
``tasks/tidy_up.yaml`` through ``/rats_core``. Afterwards it reports what the system wrote into
the memory. Ground truth (``/lab_sim/ground_truth/object``) is read only for the report's error
column, never by a RATS node.
"""
import json
import math
import os
import time

import rospkg
import yaml

TASK = "tidy_up.yaml"  # in rats_lab's share directory, tasks/
HAWK_GOAL_M = 0.05   # SPEC §1: Hawk's rough global position, 5 cm
EYE_GOAL_M = 0.005   # SPEC §1: Eye's precise local position, 5 mm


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


def wait_for_members(client, members, timeout):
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
        time.sleep(0.5)
    raise TimeoutError("after %.0f s still not registered with /rats_core: %s" % (timeout, ", ".join(missing)))


def memory_or_none(memory, path):
    try:
        return memory.get(path)
    except Exception:
        return None


def planar_error(xyz, truth_xy):
    return math.hypot(xyz[0] - truth_xy[0], xyz[1] - truth_xy[1])


def run(lab_config, client, memory, ground_truth=None, members=("hawk", "eye", "rose"), timeout=120.0, log=print,
        eye_truth=None):
    """Run the scenario; returns a report dict (``ok`` plus one row per step).

    ``client``: a rats.client.RatsClient; ``memory``: rats.member_runtime.CoreMemory;
    ``ground_truth``: optional callable returning the object's true (x, y) in map (report only);
    ``eye_truth``: optional callable returning the true top-face centre (x, y, z) in Rose's
    arm_link_0 (report only)."""
    report = {"ok": False, "steps": []}
    t0 = time.monotonic()
    registry = wait_for_members(client, members, timeout)
    log("[tidy_up] core up, members registered: %s (%.1f s)" % (", ".join(sorted(registry)), time.monotonic() - t0))

    name, data = object_data(lab_config)
    # a system run starts from an empty memory for what it writes (SPEC §10)
    for prefix in ("objects/%s" % name, "scenario"):
        for path in memory.list(prefix):
            memory.delete(path)
    memory.set("objects/%s/color" % name, data["color"])
    memory.set("objects/%s/size" % name, data["size"])
    report["steps"].append({"step": "1 object data -> memory", "ok": True,
                            "detail": "objects/%s: hsv %s..%s, size %s" % (name, data["color"]["hsv_min"],
                                                                        data["color"]["hsv_max"], data["size"])})

    with open(task_file()) as f:
        task_text = f.read()
    t1 = time.monotonic()
    try:
        result = client.call("rats_core", "run_task", {"task": task_text}, timeout=timeout)
        task_ok, task_detail = True, "task %s finished in %.1f s" % (yaml.safe_load(task_text)["task"], time.monotonic() - t1)
    except Exception as e:  # RatsError carries code and message
        result, task_ok, task_detail = {}, False, "task failed: %s" % e
    log("[tidy_up] %s" % task_detail)

    position = memory_or_none(memory, "objects/%s/position" % name)
    report["steps"].append({"step": "task " + TASK, "ok": task_ok, "detail": task_detail})
    row = {"step": "2 hawk find_obj", "ok": bool(position), "detail": "" if position else "no position",
           "position": position}
    if position and ground_truth is not None:
        truth = ground_truth()
        if truth is not None:
            row["error_m"] = planar_error(position["xyz"], truth)
            row["ok"] = row["ok"] and row["error_m"] <= HAWK_GOAL_M
            row["detail"] += "xy (%.3f, %.3f) vs truth (%.3f, %.3f): error %.1f cm (goal %.0f cm)" % (
                position["xyz"][0], position["xyz"][1], truth[0], truth[1], 100 * row["error_m"], 100 * HAWK_GOAL_M)
    report["steps"].append(row)

    eye = memory_or_none(memory, "scenario/eye_result")
    row = {"step": "3 rose candle + eye find_obj_near", "ok": bool(eye),
           "detail": "no result" if not eye else "", "position": eye and eye.get("position")}
    if eye:
        p = eye["position"]
        row["detail"] = "xyz (%.4f, %.4f, %.4f) in %s, yaw %.1f deg" % (tuple(p["xyz"]) + (p["frame"], math.degrees(p["yaw"])))
        truth = eye_truth() if eye_truth is not None else None
        if truth is not None:
            row["error_m"] = math.dist(p["xyz"], truth)
            row["ok"] = row["error_m"] <= EYE_GOAL_M
            row["detail"] += "; error %.1f mm (goal %.0f mm)" % (1000 * row["error_m"], 1000 * EYE_GOAL_M)
    report["steps"].append(row)
    report["steps"].append({"step": "4-6 drive, pick up, handover, place", "ok": None,
                            "detail": "not run yet: needs Rose's base driving/localization, pickup and the handover"})
    report["ok"] = all(s["ok"] is not False for s in report["steps"])
    report["task_result"] = result
    return report


def format_report(report):
    lines = ["", "RATS tidy-up scenario"]
    for s in report["steps"]:
        mark = {True: "ok  ", False: "FAIL", None: "skip"}[s["ok"]]
        lines.append("  [%s] %-38s %s" % (mark, s["step"], s["detail"]))
    lines.append("result: %s" % ("SUCCESS (for the steps that exist)" if report["ok"] else "FAILURE"))
    return "\n".join(lines)


def to_json(report):
    return json.dumps(report, indent=2, sort_keys=True, default=str)
