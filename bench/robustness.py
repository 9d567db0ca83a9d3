#!/usr/bin/env python3
"""The thesis' robustness protocol (thesis 7.4, issue 12 item 1), N repetitions of each scenario.

On one lab of its own (roslaunch rats_lab lab.launch on a free port): kill a random member of the
tidy-up mid-task and restart it; kill the giver or the receiver during the handover's
coordination and restart it; kill rats_core and restart it (never the master) — each time the
task must abort with MEMBER_LOST / ABORTED_BY_CORE, both robots be safe within 10 s of when it
was due (ground truth), no node hang, and the re-triggered task succeed (rats_lab.robustness,
rats_lab.ros_io.robustness). Prints every repetition's record and the tally beside the thesis'
(30/30 safe; 2 interventions per member scenario, the core: restart everything = 6).
tests/robustness/ runs one repetition of each in CI.

Run: make bench   (or: source devel/setup.bash; .venv/bin/python bench/robustness.py --reps 10 [--seed S])
"""
import argparse
import json
import random
import sys
import time

from _results import Emitter, sized


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=sized(10, 1), help="repetitions of each scenario")
    ap.add_argument("--seed", type=int, default=1, help="lab seed; victims and moments follow it")
    ap.add_argument("--scenarios", default="member,handover,core")
    ap.add_argument("--rtf", type=float, default=2.0,
                    help="lab_sim real_time_factor (motions on sim time; deadlines stay wall time)")
    args = ap.parse_args()
    from rats_lab import robustness as R
    from rats_lab import scenario
    from rats_lab.ros_io.robustness import RobustnessLab
    with open(scenario.task_file()) as f:
        members = R.task_members(f.read())
    rng = random.Random(args.seed)
    reps, t0 = [], time.monotonic()
    lab = RobustnessLab(seed=args.seed, real_time_factor=args.rtf)
    try:
        lab.start()
        for i in range(args.reps):
            for s in args.scenarios.split(","):
                p = R.plan(s, rng, members)
                t1 = time.monotonic()
                try:
                    rec = lab.repetition(p)
                except Exception as e:   # noqa: BLE001 - a broken repetition is a result, not the end
                    rec = {"scenario": s, "plan": p, "error": "%s: %s" % (type(e).__name__, e), "interventions": []}
                rec = R.judge(rec)
                rec["wall_s"] = round(time.monotonic() - t1, 1)
                reps.append(rec)
                print("rep %d %s: %s" % (i + 1, s, json.dumps(rec, default=str)), flush=True)
    finally:
        lab.close()
    summary = R.summarize(reps)
    print()
    print(R.format_summary(summary))
    print("%d repetitions in %.0f s" % (len(reps), time.monotonic() - t0))
    out = Emitter("robustness", reps=args.reps, seed=args.seed, real_time_factor=args.rtf)
    for s, v in summary.items():
        out("%s: repetitions safe within %.0f s" % (s, R.SAFE_S), v["safe"], "reps", peer="thesis 7.4",
            peer_value=R.THESIS["safe"][s], goal="%d / %d" % (v["reps"], v["reps"]), met=v["safe"] == v["reps"],
            conditions={"reps_run": v["reps"]})
        out("%s: repetitions fully ok (abort code, safe, no hang, re-trigger)" % s, v["ok"], "reps",
            goal="%d / %d" % (v["reps"], v["reps"]), met=v["ok"] == v["reps"], conditions={"reps_run": v["reps"]})
        out("%s: interventions per repetition" % s, v["interventions_mean"], "interventions", peer="thesis 7.4",
            peer_value=R.THESIS["interventions"][s], ratio=v["interventions_mean"] / R.THESIS["interventions"][s],
            ratio_of="ours / thesis", goal="<= thesis", met=v["interventions_mean"] <= R.THESIS["interventions"][s])
        out("%s: slowest robot to its safe state" % s, v["safe_s_max"], "s", goal="<= %.0f s" % R.SAFE_S,
            met=v["safe_s_max"] is not None and v["safe_s_max"] <= R.SAFE_S)
        # the deadline is wall time; a safe-state motion runs on sim time (--rtf X: 1/X of it)
        out("%s: slowest robot safe after the kill, sim time (motions as at 1x)" % s, v["kill_to_safe_sim_s_max"],
            "s", peer="the same in wall time", peer_value=v["kill_to_safe_s_max"],
            ratio=(v["kill_to_safe_sim_s_max"] / v["kill_to_safe_s_max"]
                   if v["kill_to_safe_sim_s_max"] is not None and v["kill_to_safe_s_max"] else None),
            ratio_of="sim s / wall s")
    return 0 if all(v["ok"] == v["reps"] for v in summary.values()) and summary else 1


if __name__ == "__main__":
    sys.exit(main())
