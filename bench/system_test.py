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
                       [--pipeline ours|thesis] [--out DIR] [--rtf 0] [--timeout 300]

`--variant a,b,c` cycles the variants over the runs; `--variant-runs N` (1) adds N runs per
variant the main series did not cover, so the handover-time table has all three. `--pipeline
thesis` is lab.launch pipeline:=thesis (the thesis' localization, negotiation and Hawk
correction). `--runs` defaults to 24 (6 under RATS_BENCH_QUICK). The ROS-free parts (placement,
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
from _system_test_plan import STANDOFF, VARIANTS, series_specs  # noqa: E402
from _system_test_report import write_outputs  # noqa: E402
from _system_test_run import run_series  # noqa: E402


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
    ap.add_argument("--pipeline", choices=("ours", "thesis"), default="ours")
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
    print("[system_test] %d runs (%d in the series + %d for the other variants), logs in %s"
          % (len(specs), n_series, len(specs) - n_series, work), flush=True)
    t0 = time.monotonic()
    load0 = os.getloadavg()
    rows = run_series(specs, args, opts, work)
    write_outputs(rows, n_series, args, opts, time.monotonic() - t0, load0)
    return 0


if __name__ == "__main__":
    sys.exit(main())
