"""One system-test run's row (bench/system_test.py), ROS-free: the tidy-up's report (its metrics,
rats_lab.scenario.run's interface) and the run's timing -> the CSV row, with SPEC §8's handover
time of the run's variant evaluated on the parts the handover measured.
"""
import math

from _system_test_plan import VARIANTS

RESULTS = ("ok", "fail1", "fail2", "fail3")
K_EXPECTED = {"give": 4, "take": 5, "rendezvous": 5}        # SPEC §8

# SPEC §8: the handover time of each variant from its parts. In give A holds the object; in take and
# rendezvous A is the receiver. near_X is X's linear approach, near_X_retreat its linear retreat (the
# formula's second near_X): the handover logs each under its own key (rats_youbot.handover).
FORMULAS = {
    "give": "move_A + move_B + near_B + close_B + open_A + near_B_retreat + max(move_A, move_B)",
    "take": "move_A + move_B + near_B + close_A + open_B + near_A_retreat + max(move_A, move_B)",
    "rendezvous": "max(move_A + near_A, move_B + near_B) + close_A + open_B + near_A_retreat + max(move_A, move_B)",
}
CSV_COLUMNS = ("run", "class", "variant", "pipeline", "noise", "seed", "lab_seed", "travel_x", "travel_y",
               "object_x", "object_y", "object_yaw", "start_x", "start_y", "result", "error_code", "error_message",
               "gamma_cm", "eta_x_cm", "eta_y_cm", "k_pickup", "j", "k", "iota_cm", "t_s", "t_sim_s", "rtf",
               "t_handover_s", "t_formula_s", "final_error_cm", "wall_s", "startup_s", "teardown_s", "t_parts",
               "steps", "cpu")


# ---- the SPEC §8 formulas (ROS-free) -----------------------------------------------------------------
def formula_terms(variant, parts):
    """The named durations the variant's formula uses, from a handover's t_parts (s): every linear
    stretch has its own key (``near_X`` the approach, ``near_X_retreat`` the retreat, the formula's
    second near_X); a part the log lacks counts 0."""
    p = {k: float(v) for k, v in (parts or {}).items() if isinstance(v, (int, float))}
    if variant not in FORMULAS:
        raise ValueError("variant must be one of %s, not %r" % (", ".join(VARIANTS), variant))
    names = ("move_A", "move_B", "close_A", "close_B", "open_A", "open_B", "near_A", "near_B",
             "near_A_retreat", "near_B_retreat")
    return {k: p.get(k, 0.0) for k in names}


def formula_t(variant, parts):
    """SPEC §8's handover time of ``variant`` from the measured parts (s)."""
    t = formula_terms(variant, parts)
    back = max(t["move_A"], t["move_B"])
    if variant == "give":
        return t["move_A"] + t["move_B"] + t["near_B"] + t["close_B"] + t["open_A"] + t["near_B_retreat"] + back
    if variant == "take":
        return t["move_A"] + t["move_B"] + t["near_B"] + t["close_A"] + t["open_B"] + t["near_A_retreat"] + back
    return (max(t["move_A"] + t["near_A"], t["move_B"] + t["near_B"]) + t["close_A"] + t["open_B"]
            + t["near_A_retreat"] + back)


def measured_t(parts, t_total=None):
    """The measured handover time without the negotiation (s): the handover log's t minus its
    negotiation part when the log's t is known, else the sum of the parts."""
    p = {k: float(v) for k, v in (parts or {}).items() if isinstance(v, (int, float))}
    if t_total is not None:
        return float(t_total) - p.get("negotiation", 0.0)
    return sum(v for k, v in p.items() if k != "negotiation") if p else None


# ---- one run's row (ROS-free) ------------------------------------------------------------------------
def handover_log(report):
    """The last handover log of a report (task_result.handovers), or {}."""
    res = (report or {}).get("task_result") or {}
    logs = res.get("handovers") if isinstance(res, dict) else None
    return logs[-1] if isinstance(logs, list) and logs and isinstance(logs[-1], dict) else {}


def base_axes(eta, yaw):
    """η (move_base's odom_error: map dx, dy) along Rose's base axes at ``yaw`` (no rotation during
    the drive), the thesis' convention: x > 0 = odometry ahead. (None, None) when missing."""
    if not eta or len(eta) != 2 or any(v is None for v in eta):
        return None, None
    c, s = math.cos(yaw), math.sin(yaw)
    return c * eta[0] + s * eta[1], -s * eta[0] + c * eta[1]


def _cm(v):
    return None if v is None else 100.0 * float(v)


def make_row(spec, report, opts, wall_s=None, startup_s=None, error=None, cpu=None, teardown_s=None):
    """The CSV row of one run from its spec and the tidy-up's report (report["metrics"], the
    interface of rats_lab.scenario.run); ``error``: why the run produced no report."""
    m = dict((report or {}).get("metrics") or {})
    eta_b = base_axes(m.get("eta"), spec["start"][2])
    variant = m.get("variant") or spec["variant"]
    parts = m.get("t_parts") or None
    log = handover_log(report)
    t_ho = measured_t(parts, log.get("t")) if parts else None
    t_f = formula_t(variant, parts) if parts and variant in FORMULAS else None
    result = m.get("result") if m.get("result") in RESULTS else "error"
    msg = m.get("error_message")
    if error:
        msg = error
    elif result == "error" and not msg:
        msg = "the tidy-up report has no metrics" if report else "no report"
    t_s, t_sim = m.get("t_s"), m.get("t_sim_s")
    return {
        "run": spec["run"], "class": spec["class"], "variant": variant,
        "pipeline": spec.get("pipeline", opts.get("pipeline")),
        "noise": opts.get("noise"), "seed": opts.get("seed"), "lab_seed": spec["lab_seed"],
        "travel_x": spec["travel"][0], "travel_y": spec["travel"][1], "object_x": spec["object"][0],
        "object_y": spec["object"][1], "object_yaw": spec["object"][2], "start_x": spec["start"][0],
        "start_y": spec["start"][1], "result": result,
        "error_code": m.get("error_code"), "error_message": msg, "gamma_cm": _cm(m.get("gamma_m")),
        "eta_x_cm": _cm(eta_b[0]), "eta_y_cm": _cm(eta_b[1]), "k_pickup": m.get("k_pickup"), "j": m.get("j"),
        "k": m.get("k"), "iota_cm": _cm(m.get("iota_m")), "t_s": t_s, "t_sim_s": t_sim,
        "rtf": (float(t_sim) / float(t_s)) if t_s and t_sim is not None and float(t_s) > 0 else None,
        "t_handover_s": t_ho, "t_formula_s": t_f, "final_error_cm": _cm(m.get("final_error_m")),
        "wall_s": wall_s, "startup_s": startup_s, "teardown_s": teardown_s, "t_parts": parts,
        "steps": step_times(report) or None, "cpu": cpu or None,
    }



def step_times(report):
    """{step: wall s} of a tidy-up report's steps (the ones that ran)."""
    return {st["step"]: float(st["t_s"]) for st in (report or {}).get("steps", [])
            if isinstance(st, dict) and isinstance(st.get("t_s"), (int, float)) and st.get("step") not in ("object",)}
