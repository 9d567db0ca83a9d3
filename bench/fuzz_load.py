#!/usr/bin/env python3
"""Fuzzing and load through ROS (issue 12 item 5): runs the rats fuzz rostest
(src/rats/test/rostest/fuzz.test: a toy member and rats_core on their own master) with the
bench's sizes — 2500 inputs of each of four kinds (any goal text, mutated envelopes, memory
paths/values, task files: 10 000 in all) and 8 clients × 1000 goals + 4 writers × 1000 memory
writes — and prints what it measured: inputs, crashes/hangs (any failed case), error codes,
p50/p99 round trip and throughput under load. Peers: the CI run of the same suite (1400 inputs,
8 × 50 goals) for the fuzzing; for the load figures the same suite once more with one client and no
writers (the same member, the same number of goals, sequential: the unloaded round trip). Then the lab bridge's fuzz rostest (src/lab_sim/test/rostest/bridge_fuzz.test:
brics_actuator and cmd_vel messages to lab_sim, every refusal as the driver's rules say, lab_sim
still answering) with 2500 inputs of each of its four kinds (10 000; CI 1040). Ends every process
it started (rostest owns its master and nodes).

Run: make bench   (or: source devel/setup.bash; .venv/bin/python bench/fuzz_load.py [--examples N --goals M])
"""
import argparse
import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

from _results import Emitter, sized

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--examples", type=int, default=sized(2500, 100), help="hypothesis examples per input kind (4 kinds)")
    ap.add_argument("--clients", type=int, default=8)
    ap.add_argument("--goals", type=int, default=sized(1000, 50), help="goals per client")
    ap.add_argument("--writers", type=int, default=4)
    ap.add_argument("--writes", type=int, default=sized(1000, 50), help="memory writes per writer")
    ap.add_argument("--bridge-examples", type=int, default=sized(2500, 100),
                    help="lab bridge fuzz: hypothesis examples per input kind (4 kinds)")
    args = ap.parse_args()
    rc_bridge = bridge(args.bridge_examples)
    env = dict(os.environ, RATS_FUZZ_EXAMPLES=str(args.examples), RATS_LOAD_CLIENTS=str(args.clients),
               RATS_LOAD_GOALS=str(args.goals), RATS_LOAD_WRITERS=str(args.writers),
               RATS_LOAD_WRITES=str(args.writes))
    proc, text, wall = fuzz_suite(env)
    # the unloaded peer: one client, no writers, a single example of each fuzz kind
    base_proc, base_text, _ = fuzz_suite(dict(env, RATS_FUZZ_EXAMPLES="1", RATS_LOAD_CLIENTS="1",
                                              RATS_LOAD_WRITERS="0"))
    base = LOAD_RE.search(base_text) if base_proc.returncode == 0 else None
    fuzz = re.search(r"fuzz: (\d+) inputs, (\d+) answered with a result, error codes (\{.*\})", text)
    load = re.search(r"load: .*", text)
    failures = re.search(r"\* FAILURES: (\d+)", text)
    errors = re.search(r"\* ERRORS: (\d+)", text)
    print("fuzz + load bench (rats fuzz rostest), %.0f s wall" % wall)
    print("  inputs            %s" % (fuzz.group(1) if fuzz else "?"))
    print("  answered ok       %s; error codes %s" % ((fuzz.group(2), fuzz.group(3)) if fuzz else ("?", "?")))
    print("  failed cases      %s (errors %s) -> crashes/hangs/wrong answers: %s"
          % (failures.group(1) if failures else "?", errors.group(1) if errors else "?",
             "none" if proc.returncode == 0 else "SEE LOG"))
    print("  %s" % (load.group(0) if load else "load: no figures (suite failed early)"))
    out = Emitter("fuzz_load", examples_per_kind=args.examples, clients=args.clients, goals=args.goals,
                  writers=args.writers, writes=args.writes)
    ci = "the CI run of the same suite (1400 inputs, 8 x 50 goals)"
    if fuzz:
        out("fuzz inputs answered (result or error code)", int(fuzz.group(1)), "inputs", peer=ci, peer_value=1400,
            ratio=int(fuzz.group(1)) / 1400.0, ratio_of="ours / CI", goal=">= %d inputs, 0 failed" % (4 * args.examples),
            met=int(fuzz.group(1)) >= 4 * args.examples and proc.returncode == 0)
    out("failed cases (crash, hang or wrong answer)", int(failures.group(1)) + int(errors.group(1))
        if failures and errors else None, "cases", goal="0", met=proc.returncode == 0)
    nums = LOAD_RE.search(load.group(0)) if load else None
    print("  unloaded peer     %s" % (base.group(0) if base else "no figures (the one-client run failed)"))
    if nums:
        peer = "1 client, no writers (same member, same suite)"
        for i, (name, unit) in enumerate((("goal round trip p50 under load", "ms"),
                                          ("goal round trip p99 under load", "ms"),
                                          ("goal throughput under load", "goals/s"))):
            v, pv = float(nums.group(i + 1)), float(base.group(i + 1)) if base else None
            out(name, v, unit, peer=peer, peer_value=pv, ratio=v / pv if pv else None,
                ratio_of="loaded / unloaded", conditions={"peer_goals": args.goals})
    if proc.returncode != 0:
        print(proc.stdout[-4000:])
    return proc.returncode or rc_bridge


LOAD_RE = re.compile(r"p50 ([\d.]+) ms, p99 ([\d.]+) ms, (\d+) goals/s")


def fuzz_suite(env):
    """The rats fuzz rostest with ``env``'s sizes -> (process, its output and logs, wall s)."""
    home = tempfile.mkdtemp(prefix="rats_fuzz_bench_")
    env = dict(env, ROS_HOME=home)
    t0 = time.monotonic()
    proc = subprocess.run(["rostest", "--text", "rats", "fuzz.test", "time_limit:=3000"], env=env, cwd=ROOT,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=3300)
    wall = time.monotonic() - t0
    text = output(proc, home)
    shutil.rmtree(home, ignore_errors=True)
    return proc, text, wall


def output(proc, home):
    """rostest's stdout and every log file under its ROS_HOME (the test's lines may be in either)."""
    text = proc.stdout
    for f in glob.glob(os.path.join(home, "**", "*"), recursive=True):
        if os.path.isfile(f):
            with open(f, errors="replace") as fh:
                text += fh.read()
    return text


def bridge(examples):
    """The lab bridge fuzz rostest at ``examples`` per kind; prints and emits its figures."""
    home = tempfile.mkdtemp(prefix="rats_bridge_fuzz_")
    env = dict(os.environ, RATS_BRIDGE_FUZZ_EXAMPLES=str(examples), ROS_HOME=home)
    t0 = time.monotonic()
    proc = subprocess.run(["rostest", "--text", "lab_sim", "bridge_fuzz.test", "time_limit:=3000"], env=env, cwd=ROOT,
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True, timeout=3300)
    wall = time.monotonic() - t0
    m = re.search(r"bridge fuzz: (\d+) inputs, refusals by reason (\{.*\})", output(proc, home))
    shutil.rmtree(home, ignore_errors=True)
    n = int(m.group(1)) if m else None
    print("lab bridge fuzz (lab_sim bridge_fuzz rostest), %.0f s wall" % wall)
    print("  inputs            %s; refusals by reason %s" % (n if n is not None else "?", m.group(2) if m else "?"))
    print("  result            %s" % ("every refusal as the driver's rules, lab_sim still answering"
                                     if proc.returncode == 0 else "FAILED - see the log below"))
    out = Emitter("fuzz_load", bridge_examples_per_kind=examples)
    out("lab bridge fuzz inputs (refusals as upstream, lab_sim alive)", n, "inputs",
        peer="the CI run of the same suite (1040 inputs)", peer_value=1040, ratio=(n / 1040.0) if n else None,
        ratio_of="ours / CI", goal=">= %d inputs, 0 failed" % (4 * examples),
        met=bool(n and n >= 4 * examples and proc.returncode == 0))
    if proc.returncode != 0:
        print(proc.stdout[-4000:])
    return proc.returncode


if __name__ == "__main__":
    sys.exit(main())
