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


@pytest.mark.parametrize("seed", [1, 2, 3, 17])
def test_every_y_travel_goes_to_one_side_away_from_the_window_wall(seed):
    specs = plan.place_runs(24, seed, GEO)
    ys = [s["travel"][1] for s in specs if "Y" in s["class"]]
    assert len(ys) == 16 and all(y * plan.Y_SIDE > 0 for y in ys)
    for s in specs:   # Rose faces the east wall: her right is map +y, away from the north wall (y = 0)
        if "Y" in s["class"]:
            gx, gy = plan.compose(s["start"], s["travel"])
            assert gy > s["start"][1]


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


# ---- issue 17 items 5-6: both pipelines, the combined table, --jobs, --bags ---------------------------
import argparse  # noqa: E402
import random  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402

import yaml  # noqa: E402

import _system_test_compare as compare  # noqa: E402
import system_test  # noqa: E402

with open(os.path.join(ROOT, "src", "lab_sim", "config", "thesis_table4.yaml")) as _f:
    TABLE4 = yaml.safe_load(_f)


@pytest.mark.parametrize("k,n,lo,hi", [
    # scipy.stats.binomtest(k, n).proportion_ci(method="wilson") (scipy 1.10)
    (14, 24, 0.3883466586522875, 0.7553239739018824), (0, 10, 0.0, 0.27753279986288926),
    (24, 24, 0.8620237953250198, 1.0), (71, 72, 0.9254339785252385, 0.9975440481170942),
    (5, 20, 0.11186170140766571, 0.468700877618744)])
def test_wilson_interval_against_known_values(k, n, lo, hi):
    assert compare.wilson(k, n) == (pytest.approx(lo, abs=1e-12), pytest.approx(hi, abs=1e-12))


def test_wilson_interval_edges():
    assert compare.wilson(0, 0) == (0.0, 1.0)
    lo, hi = compare.wilson(1, 2, z=1.0)
    assert lo < 0.5 < hi and hi - 0.5 == pytest.approx(0.5 - lo)


def test_combined_table_thesis_robots_and_both_pipelines(tmp_path):
    specs = plan.place_runs(6, 2, GEO)
    rows = []
    for p, reps in (("ours", [report()] * 6), ("thesis", [report("fail2", 22, iota_m=None)] + [report()] * 5)):
        rows += [row.make_row(dict(s, pipeline=p), r, dict(OPTS, pipeline="ignored"), wall_s=90.0,
                              cpu={"lab_sim": 40.0, "hawk": 10.0}) for s, r in zip(specs, reps)]
    assert {r["pipeline"] for r in rows} == {"ours", "thesis"}           # the spec's pipeline wins
    got = compare.compare(rows, TABLE4)
    assert [r["source"] for r in got] == ["thesis robots"] * 7 + ["thesis"] * 7 + ["ours"] * 7
    th = got[6]
    assert (th["class"], th["n"], th["ok"], th["fail1"], th["fail2"], th["fail3"]) == ("overall", 24, 14, 3, 1, 6)
    assert (th["wilson_lo"], th["wilson_hi"]) == compare.wilson(14, 24)
    assert got[0]["class"] == "X-short" and got[0]["eta_x_cm"] == pytest.approx(3.6)   # median of 3.2 4.1 3.5 3.7
    ours = got[-1]
    assert (ours["n"], ours["ok"], ours["fail2"]) == (6, 6, 0) and ours["rtf"] == pytest.approx(2.0)
    assert got[7]["fail2"] == 1 and got[13]["ok"] == 5
    assert "CPU lab_sim 80 %, hawk 20 %" in ours["time_top"]
    md, _ = compare.write_comparison(rows, TABLE4, str(tmp_path), command="bench/system_test.py x")
    text = open(md).read()
    assert "| the thesis on its robots (table 4) | **overall** | 24 | **14** | 58% [39, 76] | 3 / 1 / 6 / 0 |" in text
    assert "| our pipeline in lab_sim | **overall** | 6 | **6** | 100% [61, 100] | 0 / 0 / 0 / 0 |" in text
    back = compare.read_comparison(str(tmp_path / "comparison.csv"))
    assert compare.markdown(back) == compare.markdown(got)                # RESULTS.md's writer reads the csv


def test_both_pipelines_run_the_same_placements_and_lab_seeds():
    specs, _ = plan.series_specs(6, 3, ["give"], geo=GEO)
    runs = system_test.pipeline_runs(specs, ["thesis", "ours"])
    assert [r["pipeline"] for r in runs] == ["thesis", "ours"] * len(specs)
    for a, b, s in zip(runs[::2], runs[1::2], specs):
        for k in ("run", "start", "object", "lab_seed", "variant", "class"):
            assert a[k] == b[k] == s[k]
    assert all("tag" not in r for r in system_test.pipeline_runs(specs, ["ours"]))
    _, args = system_test.parse_args(["--pipeline", "thesis,ours", "--jobs", "0"])
    assert args.pipelines == ["thesis", "ours"] and args.jobs == 1 and args.bags == "failed"
    with pytest.raises(SystemExit):
        system_test.parse_args(["--pipeline", "thesis,bogus"])


def _fake_run(spec, args, work, log):
    """One run without a lab: a random wall time, a report that depends only on the spec."""
    time.sleep(random.uniform(0.0, 0.03))
    _fake_run.threads.add(threading.get_ident())
    ok = spec["lab_seed"] % 3 != 0
    rep = report() if ok else report("fail3", 23)
    rep["metrics"]["gamma_m"] = spec["lab_seed"] * 1e-6
    return {"report": rep, "wall": 1.0, "startup": 0.1, "teardown": 0.1, "cpu": None, "error": None, "bags": []}


def test_jobs_keep_the_order_placements_and_seeds_of_the_serial_run():
    specs, _ = plan.series_specs(12, 4, ["give", "take"], geo=GEO)
    runs = system_test.pipeline_runs(specs, ["thesis", "ours"])
    got = {}
    for jobs in (1, 3):
        _fake_run.threads = set()
        args = argparse.Namespace(jobs=jobs, bags="none", out="/nonexistent")
        lines = []
        got[jobs] = run.run_series(runs, args, OPTS, "/nonexistent", log=lines.append, run=_fake_run)
        assert len(lines) == len(runs)
        assert len(_fake_run.threads) == 1 if jobs == 1 else len(_fake_run.threads) <= 3
    assert got[1] == got[3]
    assert [(r["run"], r["pipeline"], r["lab_seed"]) for r in got[3]] == \
        [(s["run"], s["pipeline"], s["lab_seed"]) for s in runs]
    assert [r["gamma_cm"] for r in got[3]] == [pytest.approx(s["lab_seed"] * 1e-4) for s in runs]


def test_lab_command_pipeline_and_bag(tmp_path):
    args = argparse.Namespace(noise="on", rtf=0.0, pipeline="ours")
    spec = dict(SPEC, pipeline="thesis")
    cmd = run.lab_command(spec, args, 11311, str(tmp_path), bag_dir=str(tmp_path / "bag"))
    assert "pipeline:=thesis" in cmd and "record:=true" in cmd and "bag_dir:=%s" % (tmp_path / "bag") in cmd
    assert "record:=true" not in run.lab_command(SPEC, args, 11311, str(tmp_path)) 
    assert "pipeline:=ours" in run.lab_command(SPEC, args, 11311, str(tmp_path))
    a, b = run.run_dir(str(tmp_path), 3, "thesis"), run.run_dir(str(tmp_path), 3, "thesis")
    assert os.path.basename(a) == "thesis_run03" and os.path.basename(b) == "thesis_run03_2"
    assert len({run.lab_port() for _ in range(20)}) == 20


@pytest.mark.parametrize("mode,result,kept", [("failed", "fail2", True), ("failed", "ok", False),
                                              ("all", "ok", True), ("none", "fail1", False)])
def test_bags_of_a_run_kept_or_deleted(tmp_path, mode, result, kept):
    src = tmp_path / "run" / "bag"
    src.mkdir(parents=True)
    bags = []
    for name in ("lab_2026_0.bag", "lab_2026_1.bag"):
        (src / name).write_bytes(b"#ROSBAG")
        bags.append(str(src / name))
    dest = tmp_path / "out" / "bags"
    out = run.keep_bags(bags, mode, result, str(dest), "thesis_run03_lab10003")
    assert not any(os.path.exists(b) for b in bags)               # moved or deleted, never left behind
    if kept:
        assert [os.path.basename(p) for p in out] == ["thesis_run03_lab10003.bag", "thesis_run03_lab10003_1.bag"]
        assert all(os.path.exists(p) for p in out)
    else:
        assert out == [] and not dest.exists()


def test_series_with_bags_keeps_the_failed_runs_bag(tmp_path):
    specs = [dict(s, pipeline="ours") for s in plan.place_runs(2, 1, GEO)]

    def fake(spec, args, work, log):
        b = tmp_path / ("b%d.bag" % spec["run"])
        b.write_bytes(b"#ROSBAG")
        rep = report() if spec["run"] == 1 else report("fail1", 21)
        return {"report": rep, "wall": 1.0, "startup": 0.1, "teardown": 0.1, "cpu": None, "error": None,
                "bags": [str(b)]}
    args = argparse.Namespace(jobs=2, bags="failed", out=str(tmp_path / "out"))
    rows = run.run_series(specs, args, OPTS, str(tmp_path), log=lambda _: None, run=fake)
    kept = tmp_path / "out" / "bags" / ("run02_lab%d.bag" % specs[1]["lab_seed"])
    assert rows[0]["bags"] == [] and rows[1]["bags"] == [str(kept)] and kept.exists()
