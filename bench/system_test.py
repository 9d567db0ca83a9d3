#!/usr/bin/env python3
"""The thesis' 24-run system test (issue 10 items 4-5, SPEC §9, thesis table 4) in lab_sim.

Each run is the whole tidy-up (`rosrun rats_lab tidy_up`) against a fresh `roslaunch rats_lab
lab.launch` on its own free loopback port: a lab reset, an empty memory file, a fresh core and
fresh members (nothing a run learnt reaches the next one). 4 runs per equivalence class of
Rose's travel (X-short, X-long, X-short+Y-short, X-long+Y-short, X-short+Y-long, X-long+Y-long;
short < 0.5 m along her base axis, bench/fidelity.py's class_move), the object placed from the
seed so that the drive to it is of the run's class (object = start pose + travel + the pickup
standoff, yaw uniform). Per run γ (Hawk, planar error vs truth), η (Rose's move_base odom_error
of the drive, along her base axes as the thesis has it), k_pickup, j, k, ι, t, the final error and
the result (ok | fail1 | fail2 | fail3 with its error code, SPEC §9; `error` = the run produced no
report) go into DIR/system_test.csv, DIR/system_test.md (beside the thesis' table 4) and
DIR/system_test.png; the md adds the handover times per variant (t_parts) against SPEC §8's
formulas and where the time goes (start-up, steps, handover parts, CPU seconds per process); the
wall time and the mean real-time factor are printed.

  bench/system_test.py [--runs 24] [--seed S] [--variant give,take,rendezvous (default: the three cycled)] [--noise on|off]
                       [--pipeline ours|thesis|thesis,ours] [--out DIR] [--rtf 0] [--timeout 300]
                       [--jobs N] [--bags failed|all|none]

`--variant a,b,c` cycles the variants over the runs; `--variant-runs N` (1) adds N runs per
variant the main series did not cover, so the handover-time table has all three. `--pipeline
thesis` is lab.launch pipeline:=thesis (the thesis' localization, negotiation and Hawk
correction); `--pipeline thesis,ours` runs both on the same placements and lab seeds in one call
(run by run, the pipelines interleaved so that both meet the same load): each pipeline's outputs in
DIR/<pipeline>/, every row in DIR/system_test.csv (its `pipeline` column), and the one combined table
(thesis on its robots, thesis in lab_sim, ours in lab_sim; _system_test_compare) in DIR/comparison.md
and .csv - written for a single pipeline too. `--jobs N` runs N labs side by side (each its own
master port, ROS_HOME, TMPDIR and logs; the same placements, lab seeds and row order as serially;
default $RATS_BENCH_JOBS, else 1: tools/run_bench.py sets it from the cores). `--bags failed|all|none`
(failed): each lab records a rosbag (lab.launch record:=true) and DIR/bags/ keeps the failed runs'
(or all) - rats_lab/README.md says how to replay one in RViz. `--runs` defaults to 24 (6 under RATS_BENCH_QUICK). The ROS-free parts (placement,
formulas, CSV / markdown) are unit-tested in tests/unit/test_system_test.py.

This file is the command line; the parts (bench/_*.py are helpers, not benches): _system_test_plan
(the series: placement per class), _system_test_run (one fresh lab per run, the tidy-up, its CPU
seconds), _system_test_row (a report -> the run's row, SPEC §8's formulas), _system_test_report (csv,
md, png, the result lines).
"""
import argparse
import os
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, os.path.join(ROOT, "tools"))
sys.path.insert(0, HERE)
from _results import sized  # noqa: E402
from _system_test_compare import write_comparison  # noqa: E402
from _system_test_plan import STANDOFF, VARIANTS, series_specs  # noqa: E402
from _system_test_report import thesis_table, write_csv, write_outputs  # noqa: E402
from _system_test_run import run_series  # noqa: E402

PIPELINES = ("ours", "thesis")
JOBS_ENV = "RATS_BENCH_JOBS"


def pipeline_runs(specs, pipelines):
    """The runs of every pipeline on the same specs (placement, lab seed), interleaved run by run so
    that the pipelines meet the same load; with several pipelines each run is tagged with its own."""
    tag = len(pipelines) > 1
    return [dict(sp, pipeline=p, **({"tag": p} if tag else {})) for sp in specs for p in pipelines]


def parse_args(argv=None):
    """The options, checked (argparse exits with the usage on a bad one)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=sized(24, 6), help="runs, spread over the 6 classes (thesis: 24)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--variant", default="give,take,rendezvous",
                    help="give | take | rendezvous, or a comma list cycled over runs (default: the three cycled, "
                         "so the series measures every variant's handover time)")
    ap.add_argument("--variant-runs", type=int, default=1,
                    help="extra runs (class X-short) per variant the series did not use, for the handover times")
    ap.add_argument("--noise", choices=("on", "off"), default="on")
    ap.add_argument("--pipeline", default="ours",
                    help="ours | thesis, or a comma list (thesis,ours): each on the same placements and lab seeds")
    ap.add_argument("--jobs", type=int, default=int(os.environ.get(JOBS_ENV, "1") or 1),
                    help="labs side by side (default $%s, else 1)" % JOBS_ENV)
    ap.add_argument("--bags", choices=("failed", "all", "none"), default="failed",
                    help="record each run's rosbag and keep those of the failed runs (or all, or none) in OUT/bags")
    ap.add_argument("--out", default=os.path.join(ROOT, "test_results", "system_test"))
    ap.add_argument("--rtf", type=float, default=0.0, help="lab_sim real_time_factor (0 = as fast as it can)")
    ap.add_argument("--timeout", type=float, default=300.0, help="s (wall) for one tidy-up (the driver's ~timeout)")
    ap.add_argument("--standoff", type=float, nargs=2, default=STANDOFF,
                    help="the object in Rose's base frame at the end of the drive (m)")
    ap.add_argument("--only-runs", default="",
                    help="comma list of run numbers: re-run just these runs of the series (same placement and "
                         "lab seed, e.g. to reproduce a failure); the summary then covers only them")
    ap.add_argument("--repeat", type=int, default=1, help="run each selected run this many times")
    args = ap.parse_args(argv)
    args.repeat = max(1, args.repeat)
    args.jobs = max(1, args.jobs)
    args.pipelines = list(dict.fromkeys(p.strip() for p in args.pipeline.split(",") if p.strip()))
    if not args.pipelines or any(p not in PIPELINES for p in args.pipelines):
        ap.error("--pipeline takes %s, or a comma list of them" % " | ".join(PIPELINES))
    args.variants = [v.strip() for v in args.variant.split(",") if v.strip()]
    bad = [v for v in args.variants if v not in VARIANTS]
    if bad or not args.variants or args.runs < 1:
        ap.error("--variant takes give, take, rendezvous (comma list); --runs >= 1")
    try:
        args.only_runs = [int(x) for x in args.only_runs.split(",") if x.strip()] if args.only_runs else None
    except ValueError:
        ap.error("--only-runs takes run numbers, e.g. 16 or 3,16")
    return ap, args


def main(argv=None):
    ap, args = parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    try:
        specs, n_series = series_specs(args.runs, args.seed, args.variants, standoff=args.standoff,
                                       variant_runs=args.variant_runs, only_runs=args.only_runs, repeat=args.repeat)
    except ValueError as e:
        ap.error(str(e))
    opts = {"seed": args.seed, "noise": args.noise, "pipeline": args.pipeline, "variant": args.variant,
            "command": "bench/system_test.py " + " ".join(sys.argv[1:] if argv is None else argv)}
    work = tempfile.mkdtemp(prefix="system_test_")
    print("[system_test] %d runs (%d in the series + %d for the other variants)%s, %d lab(s) at a time, logs in %s"
          % (len(specs), n_series, len(specs) - n_series, "" if len(args.pipelines) == 1 else
             " for each of %s" % ", ".join(args.pipelines), args.jobs, work), flush=True)
    t0 = time.monotonic()
    load0 = os.getloadavg()
    rows = run_series(pipeline_runs(specs, args.pipelines), args, opts, work)
    write_all(rows, n_series, args, opts, time.monotonic() - t0, load0)
    return 0


def write_all(rows, n_series, args, opts, wall_s, load):
    """One pipeline: its outputs in --out as before. Several: each pipeline's in --out/<pipeline>/
    (its wall time the share of its runs), every row in --out/system_test.csv. Both: the combined
    table (--out/comparison.md, .csv), named on a BENCH_TABLE line for tools/run_bench.py."""
    if len(args.pipelines) == 1:
        write_outputs(rows, n_series, args, opts, wall_s, load)
    else:
        for p in args.pipelines:
            mine = [r for r in rows if r["pipeline"] == p]
            sub = argparse.Namespace(**dict(vars(args), pipeline=p, out=os.path.join(args.out, p)))
            os.makedirs(sub.out, exist_ok=True)
            write_outputs(mine, n_series, sub, dict(opts, pipeline=p), wall_s * len(mine) / len(rows), load)
        write_csv(rows, os.path.join(args.out, "system_test.csv"))
    series = [r for p in args.pipelines for r in [x for x in rows if x["pipeline"] == p][:n_series]]
    md, _ = write_comparison(series, thesis_table(), args.out, command=opts["command"])
    print("[system_test] the combined table: %s" % md)
    print("BENCH_TABLE %s" % md, flush=True)


if __name__ == "__main__":
    sys.exit(main())
