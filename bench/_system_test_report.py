"""The system test's outputs (bench/system_test.py), ROS-free: DIR/system_test.csv, system_test.md
(the runs beside the thesis' table 4, per class medians, the handover times per variant against
SPEC §8's formulas, where the time goes), system_test.png, and the result lines run_bench reads
(_results.Emitter).
"""
import csv
import json
import math
import os

import numpy as np

from _results import Emitter
from _system_test_plan import CLASSES, VARIANTS
from _system_test_row import CSV_COLUMNS, FORMULAS, K_EXPECTED, RESULTS

THESIS_OK = 14                                               # of 24 (SPEC §9)
IOTA_GOAL_M = 0.01                                           # issue 10: ι < 1 cm in every run
WALL_GOAL_S = 20 * 60.0                                      # issue 10 item 5: 24 runs <= 20 min


# ---- where the time goes -----------------------------------------------------------------------------
def time_table(rows):
    """Markdown lines: the median wall time of start-up, each step and the handover's parts, and the
    CPU seconds per process summed over the runs (what to make faster first)."""
    cols = {}
    for r in rows:
        for k, v in (("start-up (roslaunch until the task starts)", r.get("startup_s")),
                     ("shut-down", r.get("teardown_s"))):
            if v is not None:
                cols.setdefault(k, []).append(v)
        for k, v in (r.get("steps") or {}).items():
            cols.setdefault("step %s" % k, []).append(v)
        for k, v in (r.get("t_parts") or {}).items():
            cols.setdefault("  handover part %s" % k, []).append(v)
    out = ["| phase | runs | median wall s | total wall s |", "|---|---|---|---|"]
    for k, v in cols.items():
        out.append("| %s | %d | %.1f | %.0f |" % (k, len(v), float(np.median(v)), float(np.sum(v))))
    cpu = {}
    for r in rows:
        for k, v in (r.get("cpu") or {}).items():
            cpu[k] = cpu.get(k, 0.0) + v
    if cpu:
        total = sum(cpu.values())
        out += ["", "CPU seconds per process over the runs (%.0f s in all):" % total, "",
                "| process | CPU s | share |", "|---|---|---|"]
        for k, v in sorted(cpu.items(), key=lambda kv: -kv[1]):
            out.append("| %s | %.0f | %.0f %% |" % (k, v, 100.0 * v / total if total else 0.0))
    return out


# ---- system_test.csv, the summary ---------------------------------------------------------------------
def _csv_value(v):
    if v is None:
        return ""
    if isinstance(v, float):
        return "%.6g" % v
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    return str(v)


def write_csv(rows, path):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(CSV_COLUMNS)
        for r in rows:
            w.writerow([_csv_value(r.get(c)) for c in CSV_COLUMNS])


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _median(vals):
    v = [abs(float(x)) for x in vals if x is not None]
    return float(np.median(v)) if v else None


def fmt(v, spec="%.1f"):
    return "-" if v is None else (spec % v if isinstance(v, (int, float)) else str(v))


def summary(rows):
    """Counts and medians the markdown, the plot and the result lines share."""
    n = len(rows)
    counts = {r: sum(1 for x in rows if x["result"] == r) for r in RESULTS + ("error",)}
    iotas = [x["iota_cm"] for x in rows if x["iota_cm"] is not None]
    per_variant = {}
    for v in VARIANTS:
        mine = [x for x in rows if x["variant"] == v and x["t_handover_s"] is not None and x["iota_cm"] is not None]
        if mine:
            per_variant[v] = {"n": len(mine), "t": _median([x["t_handover_s"] for x in mine]),
                              "formula": _median([x["t_formula_s"] for x in mine]),
                              "k": [x["k"] for x in mine if x["k"] is not None]}
    rtfs = [(x["t_sim_s"], x["t_s"]) for x in rows if x["t_s"] and x["t_sim_s"] is not None]
    return {"n": n, "counts": counts, "iota_max_cm": max(iotas) if iotas else None, "iota_n": len(iotas),
            "per_variant": per_variant,
            "rtf": (sum(a for a, _ in rtfs) / sum(b for _, b in rtfs)) if rtfs else None}


def thesis_rows(table):
    return {r["run"]: r for r in (table or {}).get("runs", [])}




def thesis_table():
    """The thesis' table 4 (bench/fidelity.py reads it)."""
    from fidelity import thesis_table as load
    return load()


# ---- system_test.md ----------------------------------------------------------------------------------
def write_md(rows, path, opts, table=None, wall_s=None, load=None):
    """system_test.md: the runs beside the thesis' table 4 (same run number = same class when the
    series has 24 runs), the result counts, per class medians, the handover times vs SPEC §8."""
    s = summary(rows)
    th = thesis_rows(table)
    out = (_md_head(s, opts, wall_s, load) + _md_runs(rows, s, th) + _md_classes(rows, th) + _md_handover(s)
           + ["", "## Where the time goes", ""] + time_table(rows))
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")
    return s


def _md_head(s, opts, wall_s, load):
    """The title, the command, the conditions, the result counts and how a run is made."""
    c = s["counts"]
    return ["# RATS system test (thesis table 4, SPEC §9)", "",
            "`%s`" % opts.get("command", "bench/system_test.py"), "",
            "seed %s, noise %s, pipeline %s, variant %s; %d runs; wall %s; mean real-time factor %s; load %s"
            % (opts.get("seed"), opts.get("noise"), opts.get("pipeline"), opts.get("variant"), s["n"],
               "-" if wall_s is None else "%.0f s (%.1f min)" % (wall_s, wall_s / 60.0), fmt(s["rtf"], "%.2f"),
               "-" if not load else "/".join("%.2f" % x for x in load)), "",
            "**%d / %d ok** (thesis: %d / 24); failures: class 1 (pickup) %d, class 2 (negotiation) %d, "
            "class 3 (handover) %d, no report %d (thesis: 3 / 1 / 6). Max ι %s cm over %d handovers (goal < 1 cm)."
            % (c["ok"], s["n"], THESIS_OK, c["fail1"], c["fail2"], c["fail3"], c["error"],
               fmt(s["iota_max_cm"], "%.2f"), s["iota_n"]), "",
            "Each run: a fresh `roslaunch rats_lab lab.launch` (empty memory file), Rose's start and the object "
            "placed from the seed so that her drive to the object is of the run's class (x forward to the "
            "object, y to her right, away from the window wall, in every run: _system_test_plan.Y_SIDE; "
            "short < 0.5 m); η along Rose's base axes (x > 0: odometry ahead); "
            "result ok / fail1 (pickup) / fail2 (negotiation) / fail3 (handover), `error` = no report.", ""]


def _md_runs(rows, s, th):
    """## Runs: one line a run, the thesis' run of the same number beside it."""
    out = ["## Runs", "",
           "| run | class | variant | travel x, y (m) | γ (cm) | η x, y (cm) | k_pickup | j | k | ι (cm) | t (s) "
           "| final (cm) | result | thesis: γ, η, k, j, ι, result |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        t = th.get(r["run"]) if s["n"] == len(th) else None
        ref = "-" if not t else "%.1f, (%.1f, %.1f), %s, %s, %s, %s" % (
            math.hypot(*t["gamma"]), t["eta"][0], t["eta"][1], t["k"], fmt(t["j"], "%d"), fmt(t["iota"]),
            t["result"])
        msg = r["error_message"] or ""
        res = r["result"] + ("" if r["result"] == "ok" else " (%s: %s)" % (
            fmt(r["error_code"], "%d"), msg if len(msg) <= 110 else "..." + msg[-107:]))
        out.append("| %d | %s | %s | %.2f, %.2f | %s | %s, %s | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            r["run"], r["class"], r["variant"], r["travel_x"], r["travel_y"], fmt(r["gamma_cm"]),
            fmt(r["eta_x_cm"]), fmt(r["eta_y_cm"]), fmt(r["k_pickup"], "%d"), fmt(r["j"], "%d"),
            fmt(r["k"], "%d"), fmt(r["iota_cm"], "%.2f"), fmt(r["t_s"], "%.0f"), fmt(r["final_error_cm"]),
            res.replace("|", "/"), ref))
    return out


def _md_classes(rows, th):
    """## Per class: the medians of |value| per equivalence class, the thesis' in brackets."""
    out = ["", "## Per class (median |value|; thesis median in brackets)", "",
           "| class | runs | ok | γ (cm) | η x (cm) | η y (cm) | ι (cm) |", "|---|---|---|---|---|---|---|"]
    for cls in CLASSES:
        mine = [r for r in rows if r["class"] == cls]
        if not mine:
            continue
        ref = [t for t in th.values() if t["class"] == cls]
        tm = lambda f: _median([f(t) for t in ref]) if ref else None  # noqa: E731
        out.append("| %s | %d | %d | %s [%s] | %s [%s] | %s [%s] | %s |" % (
            cls, len(mine), sum(1 for r in mine if r["result"] == "ok"),
            fmt(_median([r["gamma_cm"] for r in mine])), fmt(tm(lambda t: math.hypot(*t["gamma"]))),
            fmt(_median([r["eta_x_cm"] for r in mine])), fmt(tm(lambda t: t["eta"][0])),
            fmt(_median([r["eta_y_cm"] for r in mine])), fmt(tm(lambda t: t["eta"][1])),
            fmt(_median([r["iota_cm"] for r in mine]), "%.2f")))
    return out


def _md_handover(s):
    """## Handover time per variant: measured against SPEC §8's formula, k against the expected."""
    out = ["", "## Handover time per variant vs SPEC §8 (median over the variant's completed handovers, wall s)", "",
           "measured = the handover log's t without its negotiation; formula = SPEC §8's expression of the "
           "variant evaluated on the measured parts (its last term max(move_A, move_B) models the return "
           "to candle).", "",
           "| variant | n | measured t (s) | formula t (s) | measured / formula | k (expected) | formula |",
           "|---|---|---|---|---|---|---|"]
    for v in VARIANTS:
        pv = s["per_variant"].get(v)
        if not pv:
            out.append("| %s | 0 | - | - | - | - (%d) | `%s` |" % (v, K_EXPECTED[v], FORMULAS[v]))
            continue
        ratio = pv["t"] / pv["formula"] if pv["t"] and pv["formula"] else None
        ks = sorted(set(int(k) for k in pv["k"]))
        out.append("| %s | %d | %s | %s | %s | %s (%d) | `%s` |" % (
            v, pv["n"], fmt(pv["t"]), fmt(pv["formula"]), fmt(ratio, "%.2f"),
            "/".join(str(k) for k in ks) or "-", K_EXPECTED[v], FORMULAS[v]))
    pv = s["per_variant"]
    if all(v in pv for v in VARIANTS):
        out += ["", "Expected (SPEC §8): t_rendezvous < t_give = t_take. Measured: rendezvous %.1f s, give %.1f s, "
                "take %.1f s - %s." % (pv["rendezvous"]["t"], pv["give"]["t"], pv["take"]["t"],
                                        "holds" if pv["rendezvous"]["t"] < min(pv["give"]["t"], pv["take"]["t"])
                                        else "does not hold")]
    return out


# ---- system_test.png ---------------------------------------------------------------------------------
def plot(rows, path, table=None):
    """system_test.png: γ, η and ι per run beside the thesis' table 4, and the handover times."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    th = thesis_rows(table)
    runs = [r["run"] for r in rows]
    same = len(rows) == len(th)
    fig, ax = plt.subplots(2, 2, figsize=(13, 8))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.07, top=0.91, hspace=0.35, wspace=0.2)
    colors = {"ok": "tab:green", "fail1": "tab:orange", "fail2": "tab:purple", "fail3": "tab:red", "error": "k"}

    def series(a, key, label, thesis=None, scale=1.0):
        a.plot(runs, [np.nan if r[key] is None else abs(r[key]) for r in rows], "o-", label=label + " (RATS)")
        if same and thesis:
            a.plot(runs, [abs(thesis(th[n])) * scale if thesis(th[n]) is not None else np.nan for n in runs],
                   "s--", alpha=0.6, label=label + " (thesis)")
    series(ax[0, 0], "gamma_cm", "γ", lambda t: math.hypot(*t["gamma"]))
    ax[0, 0].set_ylabel("cm")
    ax[0, 0].set_title("Hawk error γ per run")
    series(ax[0, 1], "eta_x_cm", "|η x|", lambda t: t["eta"][0])
    series(ax[0, 1], "eta_y_cm", "|η y|", lambda t: t["eta"][1])
    ax[0, 1].set_ylabel("cm")
    ax[0, 1].set_title("move_base odometry error η of the drive")
    series(ax[1, 0], "iota_cm", "ι", lambda t: t["iota"])
    ax[1, 0].axhline(100 * IOTA_GOAL_M, color="grey", ls=":", label="goal 1 cm")
    top = ax[1, 0].get_ylim()[1]
    for r in rows:
        ax[1, 0].text(r["run"], top * 0.95, r["result"].replace("fail", "F"), color=colors.get(r["result"], "k"),
                      ha="center", fontsize=7)
    ax[1, 0].set_ylabel("cm")
    ax[1, 0].set_title("handover accuracy ι and result per run")
    s = summary(rows)
    names = [v for v in VARIANTS if v in s["per_variant"]]
    x = np.arange(len(names))
    ax[1, 1].bar(x - 0.2, [s["per_variant"][v]["t"] for v in names], 0.4, label="measured")
    ax[1, 1].bar(x + 0.2, [s["per_variant"][v]["formula"] for v in names], 0.4, label="SPEC §8 formula")
    ax[1, 1].set_xticks(x)
    ax[1, 1].set_xticklabels(names)
    ax[1, 1].set_ylabel("s (wall)")
    ax[1, 1].set_title("handover time per variant")
    for a in ax.flat:
        a.legend(fontsize=7)
        a.grid(alpha=0.3)
    for a in (ax[0, 0], ax[0, 1], ax[1, 0]):
        a.set_xlabel("run")
    fig.suptitle("RATS system test: %d / %d ok (thesis 14 / 24)" % (s["counts"]["ok"], s["n"]))
    fig.savefig(path, dpi=90)
    plt.close(fig)



# ---- the result lines (run_bench) --------------------------------------------------------------------
def emit_results(rows, s, args, wall_s, n_total):
    out = Emitter("system_test", runs=s["n"], seed=args.seed, variant=args.variant, noise=args.noise,
                  pipeline=args.pipeline, rtf=args.rtf)
    c = s["counts"]
    out("runs ok", c["ok"], "runs", peer="thesis table 4 (of 24)", peer_value=THESIS_OK,
        ratio=(c["ok"] / s["n"]) / (THESIS_OK / 24.0) if s["n"] else None, ratio_of="ours / thesis success rate",
        goal="%d / %d" % (s["n"], s["n"]) if args.pipeline == "ours" and args.noise == "on" else None,
        met=(c["ok"] == s["n"]) if args.pipeline == "ours" and args.noise == "on" else None)
    for r, n_th in (("fail1", 3), ("fail2", 1), ("fail3", 6), ("error", None)):
        out("failures %s" % r, c[r], "runs", peer="thesis table 4" if n_th is not None else None, peer_value=n_th)
    out("max handover accuracy iota", s["iota_max_cm"], "cm", goal="< 1 cm in every run",
        met=(s["iota_max_cm"] is not None and s["iota_max_cm"] < 100 * IOTA_GOAL_M and s["iota_n"] == s["n"]),
        conditions={"handovers": s["iota_n"]})
    goal_s = WALL_GOAL_S / 24.0 * n_total
    out("wall time", wall_s, "s", peer="issue 10 item 5: 24 runs in 20 min", peer_value=goal_s,
        ratio=wall_s / goal_s, ratio_of="ours / goal", goal="<= %.0f s (%d runs)" % (goal_s, n_total),
        met=wall_s <= goal_s, conditions={"runs_timed": n_total})
    out("mean real-time factor", s["rtf"], "x", conditions={"requested": args.rtf})
    for v, pv in s["per_variant"].items():
        ratio = pv["t"] / pv["formula"] if pv["t"] and pv["formula"] else None
        out("handover time %s" % v, pv["t"], "s", peer="SPEC §8 formula on the measured parts",
            peer_value=pv["formula"], ratio=ratio, ratio_of="measured / formula", conditions={"n": pv["n"]})
        ks = sorted(set(int(k) for k in pv["k"]))
        out("handover k %s" % v, ks[0] if len(ks) == 1 else None, "messages", peer="SPEC §8",
            peer_value=K_EXPECTED[v], goal="= %d" % K_EXPECTED[v], met=ks == [K_EXPECTED[v]] if ks else None,
            conditions={"seen": ks})
    pv = s["per_variant"]
    if all(v in pv for v in VARIANTS):
        out("t_rendezvous / min(t_give, t_take)", pv["rendezvous"]["t"] / min(pv["give"]["t"], pv["take"]["t"]),
            "x", goal="< 1 (SPEC §8)", met=pv["rendezvous"]["t"] < min(pv["give"]["t"], pv["take"]["t"]))



# ---- all of them -------------------------------------------------------------------------------------
def write_outputs(rows, n_series, args, opts, wall_s, load):
    """The csv (every run), the md and the result lines (the series: the first ``n_series`` rows; the
    handover times of every run), the png and the closing lines, into ``args.out``."""
    series = rows[:n_series]
    table = thesis_table()
    write_csv(rows, os.path.join(args.out, "system_test.csv"))
    s = write_md(series, os.path.join(args.out, "system_test.md"), opts, table, wall_s, load)
    # the handover-time table uses every run (the extra variants' runs too)
    full = summary(rows)
    s["per_variant"] = full["per_variant"]
    if len(rows) > len(series):
        with open(os.path.join(args.out, "system_test.md"), "a") as f:
            f.write("\n(The handover times above are from the series; with the %d extra runs for the other "
                    "variants: %s.)\n" % (len(rows) - len(series), ", ".join(
                        "%s %.1f s (n=%d)" % (v, p["t"], p["n"]) for v, p in full["per_variant"].items())))
    try:
        plot(rows, os.path.join(args.out, "system_test.png"), table)
    except Exception as e:  # noqa: BLE001 - a missing matplotlib must not lose the CSV and the table
        print("[system_test] no plot: %s" % e)
    c = s["counts"]
    print("[system_test] %d / %d ok (thesis 14 / 24); fail1 %d, fail2 %d, fail3 %d, no report %d; max iota %s cm"
          % (c["ok"], s["n"], c["fail1"], c["fail2"], c["fail3"], c["error"], fmt(s["iota_max_cm"], "%.2f")))
    print("[system_test] wall time %.0f s (%.1f min) for %d runs; mean real-time factor %s; load at start %s; "
          "outputs in %s" % (wall_s, wall_s / 60.0, len(rows), fmt(s["rtf"], "%.2f"),
                             "/".join("%.2f" % x for x in load), args.out), flush=True)
    emit_results(series, s, args, wall_s, len(rows))
