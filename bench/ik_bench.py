#!/usr/bin/env python3
"""rats_ik vs Orocos KDL's numeric IK solvers on the same youBot chain and the same 10 000
reachable poses (fk of random joint vectors inside the driver limits).

Peers: KDL ChainIkSolverPos_NR_JL (seeded at mid-limits, maxiter 100, eps 1e-6) and
ChainIkSolverPos_LMA (seeded at mid-limits, maxiter 500, eps 1e-7: with its default 1e-5
and weights (1, 1, 1, 0.01, 0.01, 0.01) it stops up to ~1e-3 rad off, which would count as failure), both on the chain that
rats_ik.YoubotArm builds from THE geometry file (identical to lab_sim's URDF chain), run
  * in C++ (rats_ik._bench.kdl_ik_batch: a C++ loop over the batch, per-solve steady_clock), and
  * per call through PyKDL (python3-pykdl) on a subset.
A solve succeeds when the result reproduces the pose to 1e-5 m / 1e-4 rad inside the limits.
Goals: 100 % success, >= 100x faster than KDL's numeric solver, <= 2 us per solve in C++.

Run: make bench   (or: source devel/setup.bash; .venv/bin/python bench/ik_bench.py [--n N])
"""
import argparse
import time
import types

import numpy as np
import PyKDL

import rats_ik
from youbot_lab_description import geometry
from rats_ik import _bench
from _results import Emitter, sized

POS_TOL, ROT_TOL = 1e-5, 1e-4


def rot_err(Ra, Rb):
    R = np.einsum("...ji,...jk->...ik", Ra, Rb)
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    s = np.linalg.norm(np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                                 R[..., 1, 0] - R[..., 0, 1]], axis=-1), axis=-1) / 2.0
    return np.arctan2(s, c)


def successes(arm, Ts, Q, limits=True):
    """Boolean per pose: Q[i] (or any of Q[i, :, :] for (N, 4, 5)) reaches Ts[i] inside the limits."""
    if Q.ndim == 3:
        return np.any([successes(arm, Ts, Q[:, c], limits) for c in range(Q.shape[1])], axis=0)
    ok = ~np.isnan(Q).any(axis=1)
    if limits:
        ok &= np.all((Q >= arm.lower - 1e-12) & (Q <= arm.upper + 1e-12), axis=1)
    out = np.zeros(len(Ts), bool)
    idx = np.flatnonzero(ok)
    if len(idx):
        F = arm.fk_batch(Q[idx])
        good = (np.linalg.norm(F[:, :3, 3] - Ts[idx, :3, 3], axis=1) < POS_TOL) & \
            (rot_err(F[:, :3, :3], Ts[idx, :3, :3]) < ROT_TOL)
        out[idx[good]] = True
    return out


def row(name, success, ns, note=""):
    print("%-44s %8.2f %% %9.3f %9.3f %9.3f  %s" % (name, 100.0 * np.mean(success), np.mean(ns) / 1000.0,
                                                    np.median(ns) / 1000.0, np.percentile(ns, 99) / 1000.0, note))


def pykdl_chain(arm):
    """The same chain through PyKDL (URDF semantics, from THE geometry file)."""
    geo = geometry.load()
    chain = PyKDL.Chain()
    for j in geo["joints"]:
        origin = PyKDL.Frame(PyKDL.Rotation.RPY(*j["rpy"]), PyKDL.Vector(*j["xyz"]))
        chain.addSegment(PyKDL.Segment(j["child"], PyKDL.Joint(j["name"], origin.p, origin.M * PyKDL.Vector(*j["axis"]),
                                                                PyKDL.Joint.RotAxis), origin))
    chain.addSegment(PyKDL.Segment("tool", PyKDL.Joint(PyKDL.Joint.Fixed),
                                   PyKDL.Frame(PyKDL.Vector(*geo["tool"]["xyz"]))))
    return chain


def to_kdl_frame(T):
    return PyKDL.Frame(PyKDL.Rotation(*T[:3, :3].ravel()), PyKDL.Vector(*T[:3, 3]))


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=sized(10000, 500), help="number of poses")
    ap.add_argument("--n-python", type=int, default=sized(1000, 100), help="poses for the per-call PyKDL peers")
    ap.add_argument("--seed", type=int, default=1)
    return ap.parse_args(argv)


def random_poses(arm, n, seed):
    """(Q, Ts, configs): n random joint vectors inside the driver limits, their poses (fk) and the
    index in rats_ik.CONFIGS of each one's configuration."""
    rng = np.random.default_rng(seed)
    Q = rng.uniform(arm.lower, arm.upper, size=(n, 5))
    Ts = arm.fk_batch(Q)
    configs = np.array([rats_ik.CONFIGS.index(arm.config_of(q)) for q in Q])
    return Q, Ts, configs


def print_header(n, seed):
    print("rats_ik bench: %d reachable poses (fk of random q inside the driver limits), seed %d" % (n, seed))
    print("success = result reproduces the pose to %.0e m / %.0e rad inside the joint limits\n" % (POS_TOL, ROT_TOL))
    print("(the machine is shared: a mean above the p99 means a few solves were preempted; the batch-loop")
    print(" figure is the best of 5 passes over the whole batch without per-solve timers)\n")
    print("%-44s %10s %9s %9s %9s" % ("solver", "success", "mean us", "median", "p99 us"))


def contains_generating(Q_all, Q, tol=1e-6):
    """Boolean per pose: one of the four solutions Q_all[i] (N, 4, 5; NaN where none) is Q[i]."""
    worst = np.abs(Q_all - Q[:, None]).max(axis=2)
    return np.nanmin(np.where(np.isnan(worst), np.inf, worst), axis=1) < tol


def cpp_rats_ik(arm, Ts, Q, configs):
    """rats_ik in C++ loops: ik in the configuration of the generating q (timed per configuration
    group) and ik_all. Prints their rows; returns the figures as a namespace."""
    n = len(Ts)
    r = types.SimpleNamespace(ns_one=np.empty(n), mean_one=0.0)
    Q_one = np.full((n, 5), np.nan)
    for c in range(4):
        idx = np.flatnonzero(configs == c)
        if not len(idx):
            continue
        mean_c, each = _bench.time_ik(arm._k, Ts[idx], c, 5)
        r.ns_one[idx] = each
        r.mean_one += mean_c * len(idx) / n
        Q_one[idx] = arm._k.ik_batch(Ts[idx], c)[0]
    r.ok_one = successes(arm, Ts, Q_one)
    row("rats_ik ik (one configuration)", r.ok_one, r.ns_one, "batch-loop mean %.3f us" % (r.mean_one / 1000.0))
    r.mean_all, r.ns_all = _bench.time_ik_all(arm._k, Ts, 5)
    Q_all, _ = arm.ik_all_batch(Ts)
    r.ok_all = successes(arm, Ts, Q_all)
    contains = contains_generating(Q_all, Q)
    row("rats_ik ik_all (all 4 configurations)", r.ok_all, r.ns_all,
        "batch-loop mean %.3f us; contains the generating q: %.2f %%" % (r.mean_all / 1000.0, 100 * contains.mean()))
    return r


def cpp_kdl(arm, Ts, mid, ns_one):
    """KDL's numeric solvers in a C++ loop, seeded at mid-limits: {solver: (success, ns)}."""
    kdl = {}
    for name, solver, iters, eps in (("KDL ChainIkSolverPos_NR_JL (mid-limits seed)", "nr_jl", 100, 1e-6),
                                     ("KDL ChainIkSolverPos_LMA (mid-limits seed)", "lma", 500, 1e-7)):
        Qk, rc, ns = _bench.kdl_ik_batch(arm._k, Ts, solver, mid, iters, eps)
        ok = successes(arm, Ts, Qk) & (rc >= 0)
        kdl[solver] = (ok, ns)
        anywhere = successes(arm, Ts, Qk, limits=False) & (rc >= 0)
        row(name, ok, ns, "mean %.0fx slower than rats_ik ik; returned >= 0: %.2f %%, pose right ignoring limits: %.2f %%"
            % (np.mean(ns) / np.mean(ns_one), 100 * np.mean(rc >= 0), 100 * anywhere.mean()))
    return kdl


def python_rats_ik(arm, Ts, configs, ok_all):
    """rats_ik per call from Python (ik, ik_all) and one ik_all_batch call; returns ik's ns per call."""
    n = len(Ts)
    ns_py = np.empty(n)
    Q_py = np.full((n, 5), np.nan)
    names = [rats_ik.CONFIGS[c] for c in configs]
    ik = rats_ik.ik
    for i in range(n):
        t0 = time.perf_counter_ns()
        q = ik(Ts[i], names[i])
        ns_py[i] = time.perf_counter_ns() - t0
        if q is not None:
            Q_py[i] = q
    row("rats_ik.ik(T, config)", successes(arm, Ts, Q_py), ns_py)
    ns_pya = np.empty(n)
    for i in range(n):
        t0 = time.perf_counter_ns()
        rats_ik.ik_all(Ts[i])
        ns_pya[i] = time.perf_counter_ns() - t0
    row("rats_ik.ik_all(T)", ok_all, ns_pya)
    t0 = time.perf_counter_ns()
    arm.ik_all_batch(Ts)
    batch_ns = (time.perf_counter_ns() - t0) / n
    print("%-44s %10s %9.3f %9s %9s  (one call for all %d poses, per pose)"
          % ("rats_ik ik_all_batch (N, 4, 4)", "", batch_ns / 1000.0, "", "", n))
    return ns_py


def python_pykdl(arm, Ts, mid, ns_py):
    """PyKDL's numeric solvers per call on the poses Ts, seeded at mid-limits: {solver: ns}."""
    chain = pykdl_chain(arm)
    lo, hi, seed = PyKDL.JntArray(5), PyKDL.JntArray(5), PyKDL.JntArray(5)
    for j in range(5):
        lo[j], hi[j], seed[j] = arm.lower[j], arm.upper[j], mid[j]
    fk = PyKDL.ChainFkSolverPos_recursive(chain)
    vel = PyKDL.ChainIkSolverVel_pinv(chain)
    py_peers = [("PyKDL ChainIkSolverPos_NR_JL", PyKDL.ChainIkSolverPos_NR_JL(chain, lo, hi, fk, vel, 100, 1e-6)),
                ("PyKDL ChainIkSolverPos_LMA", PyKDL.ChainIkSolverPos_LMA(chain, 1e-7, 500))]
    frames = [to_kdl_frame(T) for T in Ts]
    py_ns = {}
    for (name, solver), key in zip(py_peers, ("nr_jl", "lma")):
        out = PyKDL.JntArray(5)
        ns = np.empty(len(frames))
        Qk = np.full((len(frames), 5), np.nan)
        for i, F in enumerate(frames):
            t0 = time.perf_counter_ns()
            rc = solver.CartToJnt(seed, F, out)
            ns[i] = time.perf_counter_ns() - t0
            if rc >= 0:
                Qk[i] = [out[j] for j in range(5)]
        ok = successes(arm, Ts, Qk)
        py_ns[key] = ns
        row(name + " (%d poses)" % len(frames), ok, ns, "mean %.0fx slower than rats_ik.ik" % (np.mean(ns) / np.mean(ns_py)))
    return py_ns


def goals_met(r):
    return r.ok_all.mean() == 1.0 and r.ok_one.mean() == 1.0 and r.mean_one <= 2000 and \
        np.mean(r.kdl["nr_jl"][1]) / np.mean(r.ns_one) >= 100


def print_summary(r):
    kdl, ns_one = r.kdl, r.ns_one
    nr_ns = np.mean(kdl["nr_jl"][1])
    print("\nsummary")
    print("  rats_ik success: ik %.2f %%, ik_all %.2f %% (goal 100 %%)" % (100 * r.ok_one.mean(), 100 * r.ok_all.mean()))
    print("  C++ per solve: ik %.3f us (batch loop), ik_all %.3f us per pose (goal <= 2 us)"
          % (r.mean_one / 1000.0, r.mean_all / 1000.0))
    print("  speed ratio vs KDL NR_JL in C++: %.0fx (ik), %.0fx (ik_all); vs LMA: %.0fx (ik)  (goal >= 100x)"
          % (nr_ns / np.mean(ns_one), nr_ns / np.mean(r.ns_all), np.mean(kdl["lma"][1]) / np.mean(ns_one)))
    print("  median ratio vs KDL in C++: NR_JL %.0fx, LMA %.0fx; per call in Python: NR_JL %.0fx"
          % (np.median(kdl["nr_jl"][1]) / np.median(ns_one), np.median(kdl["lma"][1]) / np.median(ns_one),
             np.median(r.py_ns["nr_jl"]) / np.median(r.ns_py)))
    print("  KDL success: NR_JL %.2f %%, LMA %.2f %%" % (100 * kdl["nr_jl"][0].mean(), 100 * kdl["lma"][0].mean()))
    print("  goals met: %s" % ("yes" if goals_met(r) else "NO"))


def emit_results(r, n, seed, n_py):
    out = Emitter("ik_bench", poses=n, seed=seed)
    out("rats_ik ik success", 100 * r.ok_one.mean(), "%", goal="100 %", met=r.ok_one.mean() == 1.0)
    out("rats_ik ik_all success", 100 * r.ok_all.mean(), "%", goal="100 %", met=r.ok_all.mean() == 1.0)
    out("rats_ik ik per solve, C++ batch loop", r.mean_one / 1000.0, "us", goal="<= 2 us", met=r.mean_one <= 2000)
    out("rats_ik ik_all per pose, C++ batch loop", r.mean_all / 1000.0, "us")
    for key, name in (("nr_jl", "KDL ChainIkSolverPos_NR_JL"), ("lma", "KDL ChainIkSolverPos_LMA")):
        peer_ns = np.mean(r.kdl[key][1])
        ratio = peer_ns / np.mean(r.ns_one)
        out("rats_ik ik mean per solve in C++ vs %s" % name, np.mean(r.ns_one) / 1000.0, "us", peer=name + " (C++)",
            peer_value=peer_ns / 1000.0, ratio=ratio, ratio_of="peer / ours",
            goal=">= 100x" if key == "nr_jl" else None, met=(ratio >= 100) if key == "nr_jl" else None)
        out("%s success" % name, 100 * r.kdl[key][0].mean(), "%")
    out("rats_ik.ik per call in Python vs PyKDL NR_JL (median)", np.median(r.ns_py) / 1000.0, "us",
        peer="PyKDL ChainIkSolverPos_NR_JL", peer_value=np.median(r.py_ns["nr_jl"]) / 1000.0,
        ratio=np.median(r.py_ns["nr_jl"]) / np.median(r.ns_py), ratio_of="peer / ours", conditions={"python_poses": n_py})


def main(argv=None):
    args = parse_args(argv)
    arm = rats_ik.YoubotArm()
    Q, Ts, configs = random_poses(arm, args.n, args.seed)
    mid = (arm.lower + arm.upper) / 2.0
    print_header(args.n, args.seed)
    print("-- C++ (one C++ loop over the batch, per-solve timing with steady_clock) --")
    r = cpp_rats_ik(arm, Ts, Q, configs)
    r.kdl = cpp_kdl(arm, Ts, mid, r.ns_one)
    print("-- Python, per call (including the binding and numpy conversion) --")
    n_py = min(args.n, max(args.n_python, 1))
    r.ns_py = python_rats_ik(arm, Ts, configs, r.ok_all)
    r.py_ns = python_pykdl(arm, Ts[:n_py], mid, r.ns_py)
    print_summary(r)
    emit_results(r, args.n, args.seed, n_py)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
