#!/usr/bin/env python3
"""`make bench`: run every bench/*.py in turn and write bench/RESULTS.md.

Each bench prints its own human table and, per figure, a ``BENCH_RESULT {json}`` line
(bench/_results.py). This runner streams every bench's output, collects those lines and writes
RESULTS.md: the machine (CPU, cores, RAM, OS), the date, the load average when each bench
started, and per bench the command that produced it, how it ended and a table of its figures
(value, peer, peer value, ratio, goal, met). A bench that fails, times out or prints no result
lines is marked and the tail of its output kept; the others still run.

  tools/run_bench.py [--only ik,rtt] [--quick] [--update] [--out bench/RESULTS.md] [--timeout 1800]

``--quick`` sets RATS_BENCH_QUICK=1: every bench takes its small sizes (``_results.sized``).
``--update`` re-runs only the selected benches and keeps the other benches' sections of the
existing RESULTS.md as they are, each with its own date, machine, load and sizes, so the file can
be filled in pieces (the long benches on a quiet machine). Each section carries its run as JSON in
an HTML comment (``<!-- run_bench {...} -->``), which is what ``--update`` reads back. The file is
written after every bench, so a run stopped half-way keeps the benches that finished.
Files in bench/ starting with ``_`` are helpers, not benches. A bench may name a markdown table it
wrote on a ``BENCH_TABLE <path>`` line (bench/system_test.py: its combined table of the thesis on its
robots, the thesis' pipeline and ours); the runner copies that table into the bench's section.

Labs side by side: the runner sets ``RATS_BENCH_JOBS`` (unless set) to :func:`bench_jobs`, which
bench/system_test.py takes as its ``--jobs`` default.
"""
import argparse
import datetime
import glob
import json
import os
import platform
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench"))
sys.path.insert(0, os.path.join(ROOT, "tools"))
import _results  # noqa: E402
from ros_helpers.processes import stop_group  # noqa: E402

TAIL_LINES = 25
TABLE_TAG = "BENCH_TABLE"
JOBS_ENV = "RATS_BENCH_JOBS"


def bench_jobs(cores=None):
    """Labs side by side for the system test: one per two cores. A lab at real_time_factor 0 keeps
    one core busy with lab_sim's physics alone (it steps as fast as it can) and its members, core
    and robot_state_publishers want about as much again; a second lab on the same two cores only
    splits them, so the series is not faster and each run's wall-clock bounds get tighter."""
    cores = os.cpu_count() if cores is None else cores
    return max(1, int(cores or 1) // 2)


def tables(lines, read=None):
    """The markdown tables the bench named on ``BENCH_TABLE <path>`` lines: [(path, lines)]."""
    read = read or _read
    out = []
    for line in lines:
        if line.startswith(TABLE_TAG + " "):
            path = line[len(TABLE_TAG) + 1:].strip()
            text = read(path)
            if text:
                out.append((path, text.rstrip("\n").splitlines()))
    return out


def _read(path):
    try:
        with open(path) as f:
            return f.read()
    except OSError:
        return ""


def machine_info(read=_read):
    """CPU model, cores, RAM, OS of this machine (``read(path) -> text`` is injected for tests)."""
    cpu = next((l.split(":", 1)[1].strip() for l in read("/proc/cpuinfo").splitlines()
                if l.lower().startswith("model name")), platform.processor() or "unknown")
    mem_kb = next((int(l.split()[1]) for l in read("/proc/meminfo").splitlines() if l.startswith("MemTotal:")), 0)
    osrel = dict(l.split("=", 1) for l in read("/etc/os-release").splitlines() if "=" in l)
    return {"cpu": cpu, "cores": os.cpu_count(), "ram_gib": round(mem_kb / 1024.0 ** 2, 1),
            "os": "%s, kernel %s" % (osrel.get("PRETTY_NAME", platform.system()).strip('"'), platform.release()),
            "python": platform.python_version()}


def load_average():
    try:
        return tuple(round(x, 2) for x in os.getloadavg())
    except OSError:
        return None


def discover(root, only=""):
    """bench/*.py (not _*.py) whose file name contains any of the comma-separated ``only``."""
    keys = [k.strip() for k in only.split(",") if k.strip()]
    return [b for b in sorted(glob.glob(os.path.join(root, "bench", "*.py")))
            if not os.path.basename(b).startswith("_")
            and (not keys or any(k in os.path.basename(b) for k in keys))]


def utc_now():
    return datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M UTC")


def run_one(path, root, quick, timeout, echo=True, machine=None):
    """Run one bench, streaming its output; -> dict(name, command, rc, status, seconds, load, date,
    machine, quick, results, tail): one section of RESULTS.md."""
    cmd = [sys.executable, os.path.relpath(path, root)]
    env = dict(os.environ)
    env.setdefault(JOBS_ENV, str(bench_jobs()))
    if quick:
        env[_results.QUICK_ENV] = "1"
    shown = ("%s=1 " % _results.QUICK_ENV if quick else "") + "python " + " ".join(cmd[1:])
    load = load_average()
    date = utc_now()
    t0 = time.monotonic()
    lines = []
    rc = None
    proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            stdin=subprocess.DEVNULL, universal_newlines=True, errors="replace", bufsize=1,
                            start_new_session=True)

    def pump():
        for line in proc.stdout:
            lines.append(line.rstrip("\n"))
            if echo:
                print(line, end="", flush=True)
    reader = threading.Thread(target=pump, daemon=True)
    reader.start()
    try:
        try:
            rc = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            rc = None
    finally:
        stop_group(proc, timeout=10.0)
        reader.join(timeout=10)
    results = _results.parse(lines)
    if rc is None:
        status = "TIMEOUT (%d s)" % timeout
    elif rc != 0:
        status = "FAILED (exit %d)" % rc
    elif not results:
        status = "ok, no result lines"
    else:
        status = "ok"
    human = [l for l in lines if not l.startswith(_results.TAG + " ")]
    return {"name": os.path.basename(path), "command": shown, "rc": rc, "status": status,
            "seconds": time.monotonic() - t0, "load": load, "date": date, "machine": machine or machine_info(),
            "quick": bool(quick), "results": results, "tail": human[-TAIL_LINES:], "tables": tables(lines)}


def _fmt(v):
    if v is None:
        return ""
    if isinstance(v, bool):
        return "yes" if v else "NO"
    if isinstance(v, float):
        a = abs(v)
        return "%.3g" % v if a and (a < 0.01 or a >= 1e5) else ("%.2f" % v if a < 100 else "%.0f" % v)
    return str(v).replace("|", "\\|")


def _conditions(c):
    return ", ".join("%s=%s" % (k, _fmt(v)) for k, v in sorted((c or {}).items()))


SECTION_TAG = "<!-- run_bench "


def _machine_text(m):
    return "CPU %s, %s cores, %s GiB RAM, OS %s, Python %s" % (
        m.get("cpu", "?"), m.get("cores", "?"), m.get("ram_gib", "?"), m.get("os", "?"), m.get("python", "?"))


def _load_text(load):
    return "/".join("%.2f" % x for x in load) if load else "?"


def _embed(run):
    """The run as one HTML comment line: invisible in rendered markdown, read back by ``--update``.
    JSON has ``--`` only inside strings, where ``\u002d`` stands for the second dash."""
    keep = {k: run.get(k) for k in ("name", "command", "rc", "status", "seconds", "load", "date", "machine",
                                    "quick", "results", "tables")}
    keep["tail"] = run.get("tail", []) if _shows_tail(run) else []
    return SECTION_TAG + json.dumps(keep, sort_keys=True).replace("--", "-\\u002d") + " -->"


def _shows_tail(run):
    return not run.get("results") or run.get("status") != "ok"


def parse_sections(text):
    """The runs embedded in a RESULTS.md (``render``'s comments), by bench name; a broken one is skipped."""
    runs = {}
    for line in text.splitlines():
        line = line.strip()
        if line.startswith(SECTION_TAG) and line.endswith("-->"):
            try:
                run = json.loads(line[len(SECTION_TAG):-3])
            except ValueError:
                continue
            if isinstance(run, dict) and isinstance(run.get("name"), str):
                runs[run["name"]] = run
    return runs


def merge(old, new):
    """Sections of ``old`` (by name) with the runs of ``new`` replacing theirs, in bench order."""
    runs = dict(old)
    runs.update({r["name"]: r for r in new})
    return [runs[k] for k in sorted(runs)]


def render(runs, written, argv):
    """RESULTS.md text for ``runs`` (the dicts of ``run_one``, each with its own date, machine, load, sizes)."""
    machines = []
    for r in runs:
        t = _machine_text(r.get("machine") or {})
        if t not in machines:
            machines.append(t)
    quick = [r["name"] for r in runs if r.get("quick")]
    dates = sorted(r.get("date") or "?" for r in runs)
    out = ["# RATS bench results", "",
           "Written by `tools/run_bench.py` (`make bench`); do not edit by hand. Each section below keeps the date,",
           "machine, load and sizes of its own run: `tools/run_bench.py --only X --update` re-runs some benches and",
           "keeps the others' sections.", "",
           "| | |", "|---|---|",
           "| last written (UTC) | %s |" % written,
           "| last command | `%s` |" % " ".join(argv),
           "| runs dated (UTC) | %s |" % (dates[0] if dates and dates[0] == dates[-1] else
                                          "%s .. %s" % (dates[0], dates[-1]) if dates else "-"),
           "| sizes | %s |" % ("**quick** for %s (RATS_BENCH_QUICK=1: reduced sizes, figures are indicative only)"
                                % ", ".join(quick) if quick else "full (each bench's defaults)")]
    for i, m in enumerate(machines):
        out.append("| machine%s | %s |" % (" %d" % (i + 1) if len(machines) > 1 else "", m))
    out += ["", "## Summary", "",
            "| bench | status | figures | goals met | wall s | date (UTC) | load at start | sizes |",
            "|---|---|---|---|---|---|---|---|"]
    for r in runs:
        goals = [x["met"] for x in r["results"] if x.get("met") is not None]
        out.append("| %s | %s | %d | %s | %.0f | %s | %s | %s |" % (
            r["name"], r["status"], len(r["results"]), "%d / %d" % (sum(goals), len(goals)) if goals else "-",
            r["seconds"], r.get("date") or "?", "%.2f" % r["load"][0] if r.get("load") else "?",
            "quick" if r.get("quick") else "full"))
    for r in runs:
        out += ["", "## %s" % r["name"], "", _embed(r), "",
                "`%s` - %s, %.0f s; %s, load average at start %s; %s sizes" % (
                    r["command"], r["status"], r["seconds"], r.get("date") or "?", _load_text(r.get("load")),
                    "quick" if r.get("quick") else "full"), "",
                "Machine: %s" % _machine_text(r.get("machine") or {}), ""]
        if r["results"]:
            out += ["| figure | value | unit | peer | peer value | ratio | goal | met | conditions |",
                    "|---|---|---|---|---|---|---|---|---|"]
            for x in r["results"]:
                ratio = _fmt(x.get("ratio"))
                if ratio and x.get("ratio_of"):
                    ratio += " (%s)" % _fmt(x["ratio_of"])
                out.append("| %s |" % " | ".join([
                    _fmt(x.get("figure")), _fmt(x.get("value")), _fmt(x.get("unit")), _fmt(x.get("peer")),
                    _fmt(x.get("peer_value")), ratio, _fmt(x.get("goal")), _fmt(x.get("met")),
                    _conditions(x.get("conditions"))]))
        for path, lines in r.get("tables") or []:
            # the table's own title (first line "# ...") becomes a bold line inside the section
            body = [("**%s**" % l.lstrip("# ")) if l.startswith("# ") else l for l in lines]
            out += ["", "From `%s`:" % os.path.relpath(path, ROOT) if path.startswith(ROOT) else "From `%s`:" % path,
                    ""] + body
        if _shows_tail(r):
            out += ["", "Last %d lines of its output:" % len(r["tail"]), "", "```"] + r["tail"] + ["```"]
    return "\n".join(out) + "\n"


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--root", default=ROOT)
    parser.add_argument("--only", default="", help="comma-separated parts of bench file names to run")
    parser.add_argument("--quick", action="store_true", help="small sizes (RATS_BENCH_QUICK=1)")
    parser.add_argument("--update", action="store_true",
                        help="keep the sections of the benches not run from the existing results file")
    parser.add_argument("--out", default=None, help="results file (default <root>/bench/RESULTS.md)")
    parser.add_argument("--timeout", type=float, default=3600.0, help="s per bench")
    parser.add_argument("--quiet", action="store_true", help="do not echo the benches' output")
    args = parser.parse_args(argv)
    benches = discover(args.root, args.only)
    if not benches:
        print("[bench] no benchmarks in bench/ match %r" % args.only)
        return 1
    out = args.out or os.path.join(args.root, "bench", "RESULTS.md")
    old = {}
    if args.update and os.path.exists(out):
        old = parse_sections(_read(out))
        if not old:   # refuse rather than drop what the file holds
            print("[bench] --update: %s has no run_bench sections to keep (written by hand or by an older "
                  "run_bench?); move it away or run without --update" % out)
            return 2
    machine = machine_info()
    runs = []
    for b in benches:
        print("\n[bench] ===== %s =====" % os.path.basename(b), flush=True)
        runs.append(run_one(b, args.root, args.quick, args.timeout, echo=not args.quiet, machine=machine))
        # after every bench: a run that is stopped later keeps what has finished
        with open(out + ".tmp", "w") as f:
            f.write(render(merge(old, runs), utc_now(), ["tools/run_bench.py"] + list(argv)))
        os.replace(out + ".tmp", out)
    print("\n[bench] summary (written to %s%s)" % (
        os.path.relpath(out, os.getcwd()), ", kept %d other section(s)" % len(set(old) - {r["name"] for r in runs})
        if args.update else ""))
    for r in runs:
        print("[bench]   %-28s %-22s %3d figures %6.1f s" % (r["name"], r["status"], len(r["results"]), r["seconds"]))
    return 0 if all(r["rc"] == 0 for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
