"""The system test's one combined table (issue 17 item 5), ROS-free: the thesis on its robots (table 4,
14 / 24), the thesis' pipeline in lab_sim and ours in lab_sim, per class and overall, with Wilson 95 %
intervals of the success rate, the failure mix, the medians of γ, η, k, j, ι and where the time goes.

:func:`compare` -> the table's rows (dicts, one per source and class); :func:`write_comparison` writes
DIR/comparison.md and DIR/comparison.csv; :func:`markdown` renders rows (also those read back from a
comparison.csv, :func:`read_comparison`), which is what bench/RESULTS.md's writer includes
(tools/run_bench.py reads the md a bench names on a ``BENCH_TABLE <path>`` line).
"""
import csv
import math
import os

import numpy as np

from _system_test_plan import CLASSES

Z95 = 1.959963984540054          # the standard normal's 97.5 % quantile
SOURCES = (("thesis robots", "the thesis on its robots (table 4)"),
           ("thesis", "the thesis' pipeline in lab_sim"),
           ("ours", "our pipeline in lab_sim"))
OVERALL = "overall"
COLUMNS = ("source", "class", "n", "ok", "rate", "wilson_lo", "wilson_hi", "fail1", "fail2", "fail3", "error",
           "gamma_cm", "eta_x_cm", "eta_y_cm", "k_pickup", "j", "iota_cm", "t_s", "wall_s", "startup_s", "rtf",
           "time_top")


def wilson(k, n, z=Z95):
    """The Wilson score interval (lo, hi) of a success rate k / n (Wilson 1927): the p whose normal
    test against k / n is not rejected at ``z``; (0, 1) for n = 0. Unlike the Wald interval it stays
    inside [0, 1] and is not empty at k = 0 or k = n."""
    if n <= 0:
        return 0.0, 1.0
    p = float(k) / n
    z2 = z * z
    centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n)
    half = z / (1.0 + z2 / n) * math.sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def _med(vals):
    v = [abs(float(x)) for x in vals if x is not None and x != ""]
    return float(np.median(v)) if v else None


def thesis_as_rows(table):
    """Table 4's runs in the system test's row shape (γ the planar error, k_pickup the thesis' k)."""
    out = []
    for t in (table or {}).get("runs", []):
        out.append({"class": t["class"], "result": t["result"], "gamma_cm": math.hypot(*t["gamma"]),
                    "eta_x_cm": t["eta"][0], "eta_y_cm": t["eta"][1], "k_pickup": t["k"], "j": t.get("j"),
                    "iota_cm": t.get("iota")})
    return out


def top_time(rows, n=3):
    """Where the time goes in ``rows``: the ``n`` steps with the largest median wall time and the
    ``n`` processes with the most CPU seconds, as a short text."""
    steps, cpu = {}, {}
    for r in rows:
        for k, v in (r.get("steps") or {}).items():
            steps.setdefault(k, []).append(float(v))
        for k, v in (r.get("cpu") or {}).items():
            cpu[k] = cpu.get(k, 0.0) + float(v)
    med = sorted(((float(np.median(v)), k) for k, v in steps.items()), reverse=True)[:n]
    total = sum(cpu.values())
    parts = ["steps " + ", ".join("%s %.0f s" % (k, v) for v, k in med)] if med else []
    if total:
        parts.append("CPU " + ", ".join("%s %.0f %%" % (k, 100.0 * v / total)
                                         for k, v in sorted(cpu.items(), key=lambda kv: -kv[1])[:n]))
    return "; ".join(parts)


def group_row(source, cls, rows):
    """One line of the table: ``rows`` (all of one source, one class or all classes)."""
    n = len(rows)
    c = {r: sum(1 for x in rows if x["result"] == r) for r in ("ok", "fail1", "fail2", "fail3")}
    lo, hi = wilson(c["ok"], n)
    rtfs = [(x.get("t_sim_s"), x.get("t_s")) for x in rows if x.get("t_s") and x.get("t_sim_s") is not None]
    return {"source": source, "class": cls, "n": n, "ok": c["ok"], "rate": c["ok"] / n if n else None,
            "wilson_lo": lo, "wilson_hi": hi, "fail1": c["fail1"], "fail2": c["fail2"], "fail3": c["fail3"],
            "error": n - sum(c.values()),
            "gamma_cm": _med(x.get("gamma_cm") for x in rows), "eta_x_cm": _med(x.get("eta_x_cm") for x in rows),
            "eta_y_cm": _med(x.get("eta_y_cm") for x in rows), "k_pickup": _med(x.get("k_pickup") for x in rows),
            "j": _med(x.get("j") for x in rows), "iota_cm": _med(x.get("iota_cm") for x in rows),
            "t_s": _med(x.get("t_s") for x in rows), "wall_s": _med(x.get("wall_s") for x in rows),
            "startup_s": _med(x.get("startup_s") for x in rows),
            "rtf": (sum(float(a) for a, _ in rtfs) / sum(float(b) for _, b in rtfs)) if rtfs else None,
            "time_top": top_time(rows)}


def compare(rows, table=None, classes=CLASSES):
    """The table's rows: per source (the thesis' robots from ``table``, then each pipeline of ``rows``
    by its ``pipeline`` field, thesis before ours) each class that has runs, then overall."""
    by = [("thesis robots", thesis_as_rows(table))]
    names = [p for p, _ in SOURCES[1:]]
    for p in sorted({r.get("pipeline") for r in rows}, key=lambda p: (names.index(p) if p in names else 9, str(p))):
        by.append((p, [r for r in rows if r.get("pipeline") == p]))
    out = []
    for source, mine in by:
        if not mine:
            continue
        for cls in classes:
            sub = [r for r in mine if r["class"] == cls]
            if sub:
                out.append(group_row(source, cls, sub))
        out.append(group_row(source, OVERALL, mine))
    return out


def _f(v, spec="%.1f"):
    if v is None or v == "":
        return "-"
    return spec % float(v)


def markdown(table_rows):
    """The combined table as markdown lines (rows of :func:`compare` or :func:`read_comparison`)."""
    names = dict(SOURCES)
    out = ["| source | class | n | ok | rate [Wilson 95 %] | fail1 / fail2 / fail3 / no report | γ (cm) "
           "| η x, y (cm) | k | j | ι (cm) | t (s) | wall, start-up (s) | RTF | where the time goes |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in table_rows:
        overall = r["class"] == OVERALL
        b = "**" if overall else ""
        out.append("| %s | %s%s%s | %d | %s%d%s | %s%% [%s, %s] | %d / %d / %d / %d | %s | %s, %s | %s | %s | %s "
                   "| %s | %s, %s | %s | %s |" % (
                       names.get(r["source"], r["source"]), b, r["class"], b, int(r["n"]), b, int(r["ok"]), b,
                       _f(100.0 * float(r["rate"]) if r["rate"] not in (None, "") else None, "%.0f"),
                       _f(100.0 * float(r["wilson_lo"]), "%.0f"), _f(100.0 * float(r["wilson_hi"]), "%.0f"),
                       int(r["fail1"]), int(r["fail2"]), int(r["fail3"]), int(r["error"]), _f(r["gamma_cm"]),
                       _f(r["eta_x_cm"]), _f(r["eta_y_cm"]), _f(r["k_pickup"], "%g"), _f(r["j"], "%g"),
                       _f(r["iota_cm"], "%.2f"), _f(r["t_s"], "%.0f"), _f(r["wall_s"], "%.0f"),
                       _f(r["startup_s"], "%.0f"), _f(r["rtf"], "%.2f"), r.get("time_top") or "-"))
    return out


def legend():
    return ["Medians of |value| per source and class; η = odometry - laser along Rose's base axes (table 4's o - l); "
            "k = the pickup's correction attempts (table 4's k), j = negotiation rounds, ι = handover accuracy; "
            "t = the tidy-up's wall time, wall = launch to the driver's end, RTF = sim s / wall s over the runs. "
            "The rate's interval is Wilson's 95 % score interval; the thesis' robots give no times."]


def write_comparison(rows, table, out_dir, title="RATS system test: thesis on its robots, thesis in lab_sim, ours",
                     command=None):
    """DIR/comparison.csv and DIR/comparison.md of :func:`compare`; -> (md path, the table's rows)."""
    got = compare(rows, table)
    csv_path, md_path = os.path.join(out_dir, "comparison.csv"), os.path.join(out_dir, "comparison.md")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        for r in got:
            w.writerow(["" if r[c] is None else (repr(r[c]) if isinstance(r[c], float) else r[c])
                        for c in COLUMNS])
    head = ["# %s" % title, ""] + (["`%s`" % command, ""] if command else [])
    with open(md_path, "w") as f:
        f.write("\n".join(head + markdown(got) + [""] + legend()) + "\n")
    return md_path, got


def read_comparison(path):
    """The rows of a comparison.csv (numbers as text; :func:`markdown` takes them)."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))
