"""Unit (no master): the ROS-free parts of bench/system_test.py (its bench/_system_test_*.py parts) -
placement per equivalence class from the seed, SPEC §8's handover-time formulas, the run rows, CSV /
markdown / PNG writing, the /proc readers and the end of a run's process tree."""
import math
import os
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import _system_test_plan as plan  # noqa: E402
import _system_test_report as outputs  # noqa: E402
import _system_test_row as row  # noqa: E402
import _system_test_run as run  # noqa: E402

GEO = plan.LabGeometry(plan.lab_config())


def test_runs_spread_over_the_classes_in_blocks():
    assert plan.class_counts(24) == [4] * 6
    assert plan.class_counts(6) == [1] * 6
    assert plan.class_counts(7) == [2, 1, 1, 1, 1, 1]
    specs = plan.place_runs(24, 3, GEO)
    assert [s["run"] for s in specs] == list(range(1, 25))
    assert [s["class"] for s in specs] == [c for c in plan.CLASSES for _ in range(4)]   # as thesis table 4


@pytest.mark.parametrize("seed", [1, 2, 17])
def test_each_run_travels_in_its_class_to_an_object_the_hawk_sees(seed):
    for s in plan.place_runs(24, seed, GEO, variants=("give", "take")):
        dx, dy = s["travel"]
        assert plan.travel_class(dx, dy) == s["class"], s
        assert dx > 0                                    # forward: the object lies ahead of Rose
        if "short" in s["class"].split("+")[0]:
            assert abs(dx) < 0.5
        ox, oy, oyaw = s["object"]
        assert GEO.in_view(ox, oy) and -math.pi <= oyaw <= math.pi
        sx, sy, syaw = s["start"]
        assert syaw == pytest.approx(math.pi)
        # the drive ends with the object at the pickup standoff in Rose's base frame
        c, si = math.cos(syaw), math.sin(syaw)
        gx, gy = sx + c * dx - si * dy, sy + si * dx + c * dy
        local = (c * (ox - gx) + si * (oy - gy), -si * (ox - gx) + c * (oy - gy))
        assert local == pytest.approx(plan.STANDOFF, abs=1e-9)
        assert GEO.base_ok(sx, sy) and GEO.base_ok(gx, gy) and GEO.path_ok((sx, sy), (gx, gy))
        assert s["variant"] == ("give", "take")[(s["run"] - 1) % 2]


def test_placement_is_seeded_and_six_runs_are_the_first_of_each_class():
    a, b, c = plan.place_runs(24, 5, GEO), plan.place_runs(24, 5, GEO), plan.place_runs(24, 6, GEO)
    assert [x["object"] for x in a] == [x["object"] for x in b]
    assert [x["start"] for x in a] == [x["start"] for x in b]
    assert all(x["object"] != y["object"] for x, y in zip(a, c))
    six = plan.place_runs(6, 5, GEO)
    assert [x["object"] for x in six] == [a[4 * i]["object"] for i in range(6)]
    assert [x["lab_seed"] for x in six] == [a[4 * i]["lab_seed"] for i in range(6)]
    assert len({x["lab_seed"] for x in a}) == 24


def test_series_adds_the_missing_variants_and_selects_runs():
    specs, n = plan.series_specs(6, 5, ["give"], geo=GEO)
    assert n == 6 and [s["run"] for s in specs] == list(range(1, 9))
    assert [s["variant"] for s in specs] == ["give"] * 6 + ["take", "rendezvous"]
    assert [s["lab_seed"] for s in specs[6:]] == [5 * 10000 + 9000 + 7, 5 * 10000 + 9000 + 8]
    assert [s["object"] for s in specs[:6]] == [s["object"] for s in plan.place_runs(6, 5, GEO)]
    assert len(plan.series_specs(6, 5, list(plan.VARIANTS), geo=GEO)[0]) == 6     # every variant cycled
    picked, n = plan.series_specs(6, 5, ["give"], only_runs=[7, 2], repeat=2, geo=GEO)
    assert n == 4 and [s["run"] for s in picked] == [2, 2, 7, 7]
    assert picked[0] == specs[1] and picked[2] == specs[6]
    with pytest.raises(ValueError, match="no run \\[9\\]"):
        plan.series_specs(6, 5, ["give"], only_runs=[9], geo=GEO)


def test_geometry_refuses_walls_table_boxes_and_blind_spots():
    assert not GEO.base_ok(0.2, 2.0)                     # in the east wall
    assert not GEO.base_ok(2.0, 3.3)                     # in Dummy's table
    assert GEO.base_ok(2.0, 1.5)
    assert not GEO.in_view(2.0, 3.6)                     # under the table: outside the Hawk's floor view
    assert GEO.in_view(2.0, 1.5)
    bx, by = GEO.boxes[0]
    assert not GEO.path_ok((bx - 1.0, by), (bx + 1.0, by))


def test_spec8_formulas_on_measured_parts():
    # every linear stretch under its own key: near_X the approach, near_X_retreat the retreat
    parts = {"move_A": 3.0, "move_B": 4.0, "near_A": 2.0, "near_B": 1.0, "close_A": 0.5, "close_B": 0.6,
             "open_A": 0.7, "open_B": 0.8, "negotiation": 9.0, "candle": 5.0, "near_B_retreat": 1.5,
             "near_A_retreat": 0.9}
    # give: move_A + move_B + near_B + close_B + open_A + near_B(retreat) + max(move_A, move_B)
    assert row.formula_t("give", parts) == pytest.approx(3 + 4 + 1 + 0.6 + 0.7 + 1.5 + 4)
    # take: ... + close_A + open_B + near_A (A's retreat)
    assert row.formula_t("take", parts) == pytest.approx(3 + 4 + 1 + 0.5 + 0.8 + 0.9 + 4)
    # rendezvous: A's approach (near_A) in the max, its retreat (near_A_retreat) after open_B
    assert row.formula_t("rendezvous", parts) == pytest.approx(max(3 + 2, 4 + 1) + 0.5 + 0.8 + 0.9 + 4)
    assert row.formula_t("rendezvous", dict(parts, near_A=3.0)) == \
        pytest.approx(max(3 + 3, 4 + 1) + 0.5 + 0.8 + 0.9 + 4)
    # a part the log lacks counts 0 (never another part's value)
    assert row.formula_t("give", {k: v for k, v in parts.items() if k != "near_B_retreat"}) == \
        pytest.approx(3 + 4 + 1 + 0.6 + 0.7 + 0 + 4)
    with pytest.raises(ValueError):
        row.formula_t("throw", parts)
    assert row.measured_t(parts, 40.0) == pytest.approx(31.0)
    assert row.measured_t({"a": 1.0, "negotiation": 5.0}) == pytest.approx(1.0)
    assert row.measured_t({}) is None


SPEC = {"run": 3, "class": "X-long", "variant": "give", "travel": (0.7, 0.0), "start": (2.5, 1.2, math.pi),
        "object": (1.4, 1.2, 0.3), "lab_seed": 10003}
OPTS = {"seed": 1, "noise": "on", "pipeline": "ours", "variant": "give"}


def report(result="ok", code=0, **kw):
    m = {"variant": "give", "result": result, "error_code": code, "error_message": "" if result == "ok" else "boom",
         "gamma_m": 0.012, "eta": [0.031, -0.004], "k_pickup": 1, "j": 2, "k": 4, "iota_m": 0.003, "t_s": 80.0,
         "t_sim_s": 160.0, "t_parts": {"move_A": 3.0, "move_B": 4.0, "near_B": 1.0, "close_B": 0.6, "open_A": 0.7,
                                       "near_B_retreat": 1.5, "negotiation": 6.0, "candle": 4.5},
         "final_error_m": 0.008}
    m.update(kw)
    return {"ok": result == "ok", "metrics": m, "task_result": {"handovers": [{"t": 23.0}]}}


def test_row_from_the_report_metrics():
    r = row.make_row(SPEC, report(), OPTS, wall_s=100.0, startup_s=20.0)
    # η along Rose's base axes (yaw pi: base x = map -x)
    assert r["result"] == "ok" and r["gamma_cm"] == pytest.approx(1.2)
    assert (r["eta_x_cm"], r["eta_y_cm"]) == (pytest.approx(-3.1), pytest.approx(0.4))
    assert row.base_axes([0.01, 0.02], math.pi / 2) == (pytest.approx(0.02), pytest.approx(-0.01))
    assert row.base_axes(None, 0.0) == (None, None)
    assert r["iota_cm"] == pytest.approx(0.3) and r["rtf"] == pytest.approx(2.0)
    assert r["t_handover_s"] == pytest.approx(17.0) and r["t_formula_s"] == pytest.approx(14.8)
    bad = row.make_row(SPEC, report("fail3", 23, iota_m=None, k=3), OPTS)
    assert bad["result"] == "fail3" and bad["error_code"] == 23 and bad["iota_cm"] is None
    lost = row.make_row(SPEC, None, OPTS, error="no ROS master within 120 s")
    assert lost["result"] == "error" and "master" in lost["error_message"] and lost["gamma_cm"] is None
    old = row.make_row(SPEC, {"ok": True, "steps": []}, OPTS)
    assert old["result"] == "error" and "no metrics" in old["error_message"]


def test_csv_md_and_png(tmp_path):
    specs = plan.place_runs(6, 2, GEO)
    reps = [report(), report("fail1", 21, iota_m=None, j=None, k=None, t_parts=None), report(),
            report("fail2", 22, iota_m=None), report(variant="take", k=5), None]
    rows = [row.make_row(s, r, OPTS, wall_s=90.0) for s, r in zip(specs, reps)]
    outputs.write_csv(rows, str(tmp_path / "system_test.csv"))
    back = outputs.read_csv(str(tmp_path / "system_test.csv"))
    assert [b["result"] for b in back] == ["ok", "fail1", "ok", "fail2", "ok", "error"]
    assert set(row.CSV_COLUMNS) <= set(back[0]) and back[1]["iota_cm"] == ""
    s = outputs.write_md(rows, str(tmp_path / "system_test.md"), OPTS, table=None, wall_s=600.0, load=(1.0, 2.0, 3.0))
    text = (tmp_path / "system_test.md").read_text()
    assert "**3 / 6 ok** (thesis: 14 / 24)" in text
    assert "class 1 (pickup) 1, class 2 (negotiation) 1, class 3 (handover) 0, no report 1" in text
    assert s["counts"] == {"ok": 3, "fail1": 1, "fail2": 1, "fail3": 0, "error": 1}
    # the handover times of completed handovers only (the fail2 run logged parts but no handover)
    assert s["per_variant"]["give"]["n"] == 2 and s["per_variant"]["take"]["k"] == [5]
    assert "| rendezvous | 0 |" in text and row.FORMULAS["give"] in text
    outputs.plot(rows, str(tmp_path / "system_test.png"))
    assert (tmp_path / "system_test.png").read_bytes()[:4] == b"\x89PNG"


def test_markdown_sets_the_thesis_run_beside_ours(tmp_path):
    table = {"runs": [{"run": i + 1, "class": c, "gamma": [3.0, 4.0], "eta": [1.0, -2.0], "k": 0, "j": 2,
                       "iota": 0.5, "result": "ok"} for i, c in enumerate(plan.CLASSES)]}
    rows = [row.make_row(s, report(), OPTS) for s in plan.place_runs(6, 4, GEO)]
    outputs.write_md(rows, str(tmp_path / "m.md"), OPTS, table=table)
    text = (tmp_path / "m.md").read_text()
    assert "5.0, (1.0, -2.0), 0, 2, 0.5, ok" in text          # |γ| = 5 cm of the thesis' run
    assert "| X-long | 1 | 1 | 1.2 [5.0] | 3.1 [1.0] | 0.4 [2.0] | 0.30 |" in text   # medians of |value|
    assert outputs.summary(rows)["rtf"] == pytest.approx(2.0)


def test_cpu_of_a_process_tree_and_the_time_table(tmp_path):
    import subprocess
    import time
    child = subprocess.Popen([sys.executable, "-c", "import time\nwhile True: pass", "__name:=burner"])
    try:
        deadline = time.monotonic() + 30.0
        cpu = {}
        while time.monotonic() < deadline and cpu.get("burner", 0.0) <= 0.0:
            cpu = run.tree_cpu(os.getpid())
            time.sleep(0.05)
    finally:
        child.kill()
        child.wait()
    assert cpu.get("burner", 0.0) > 0.0                   # the child's CPU, under its ROS name
    assert run.node_name(["/usr/bin/python3", "/opt/x/rosmaster", "--core"]) == "rosmaster"
    rows = [{"startup_s": 20.0, "steps": {"find": 4.0, "drive": 9.0}, "t_parts": {"move_A": 7.0},
             "cpu": {"lab_sim": 30.0, "rose": 10.0}},
            {"startup_s": 30.0, "steps": {"find": 6.0}, "cpu": {"lab_sim": 50.0}}]
    text = "\n".join(outputs.time_table(rows))
    assert "| step find | 2 | 5.0 | 10 |" in text
    assert "| start-up (roslaunch until the task starts) | 2 | 25.0 | 50 |" in text
    assert "| lab_sim | 80 | 89 % |" in text
    assert row.step_times({"steps": [{"step": "object", "t_s": 0.0}, {"step": "find", "t_s": 3.5},
                                    {"step": "place", "t_s": None}]}) == {"find": 3.5}


def test_end_tree_ends_a_process_and_what_it_started_in_other_sessions():
    import subprocess
    import time
    code = ("import subprocess, sys, time\n"
            "c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(120)'], start_new_session=True)\n"
            "print(c.pid, flush=True)\n"
            "time.sleep(120)\n")
    parent = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, universal_newlines=True)
    try:
        child = int(parent.stdout.readline())
        assert child in run.descendants(parent.pid)
        assert run.end_tree(parent.pid, grace=10.0) == set()
        parent.wait(timeout=10.0)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and os.path.exists("/proc/%d" % child) and not run._zombie(child):
            time.sleep(0.05)
        assert not os.path.exists("/proc/%d" % child) or run._zombie(child)
    finally:
        if parent.poll() is None:
            parent.kill()
            parent.wait()


def test_end_tree_ends_an_orphan_of_the_run_by_its_marker(tmp_path):
    """A node whose roslaunch ended first is re-parented to init: no descendant of the lab any
    more, still ended because its command line names the run's directory."""
    import subprocess
    import time
    marker = str(tmp_path / "ros_home")
    code = ("import subprocess, sys\n"
            "c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(120)', '__log:=%s/x.log'],\n"
            "                     stdout=subprocess.DEVNULL, start_new_session=True)\n"
            "print(c.pid, flush=True)\n" % marker)
    parent = subprocess.run([sys.executable, "-c", code], stdout=subprocess.PIPE, universal_newlines=True,
                            timeout=30.0)
    orphan = int(parent.stdout.strip())
    try:
        assert orphan in run.marked(marker) and orphan not in run.descendants(os.getpid())
        assert run.end_tree(999999999, grace=5.0, marker=marker) == set()
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and os.path.exists("/proc/%d" % orphan) and not run._zombie(orphan):
            time.sleep(0.05)
        assert not os.path.exists("/proc/%d" % orphan) or run._zombie(orphan)
    finally:
        if os.path.exists("/proc/%d" % orphan):
            os.kill(orphan, 9)
