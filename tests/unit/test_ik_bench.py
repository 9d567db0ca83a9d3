"""Unit (no master): bench/ik_bench.py's parts - the "contains the generating q" check on crafted
solutions, and the whole bench on a few poses (its rows, summary and result lines)."""
import os
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import _results  # noqa: E402
import ik_bench  # noqa: E402


def test_contains_generating_skips_missing_and_partial_solutions():
    Q = np.zeros((4, 5))
    Q_all = np.full((4, 4, 5), np.nan)
    Q_all[0, 2] = 0.0              # the generating q among configurations without a solution
    Q_all[1, 0] = 1e-3             # only another solution
    Q_all[2, 1, :4] = 0.0          # a row with a NaN joint is no solution
    Q_all[3, 3] = 5e-7             # within the tolerance
    assert ik_bench.contains_generating(Q_all, Q).tolist() == [True, False, False, True]


def test_random_poses_are_reproducible_and_their_own_configuration():
    arm = ik_bench.rats_ik.YoubotArm()
    Q, Ts, configs = ik_bench.random_poses(arm, 20, 5)
    Q2, _, _ = ik_bench.random_poses(arm, 20, 5)
    assert np.array_equal(Q, Q2) and Ts.shape == (20, 4, 4)
    assert np.all((Q >= arm.lower) & (Q <= arm.upper))
    assert [ik_bench.rats_ik.CONFIGS[c] for c in configs] == [arm.config_of(q) for q in Q]


def test_the_bench_runs_on_a_few_poses(capsys):
    assert ik_bench.main(["--n", "40", "--n-python", "5", "--seed", "2"]) == 0
    out = capsys.readouterr().out
    records = {r["figure"]: r for r in _results.parse(out.splitlines())}
    assert len(records) == 9 and all(r["conditions"]["poses"] == 40 for r in records.values())
    assert records["rats_ik ik success"]["value"] == 100.0 and records["rats_ik ik_all success"]["value"] == 100.0
    assert "contains the generating q: 100.00 %" in out and "PyKDL ChainIkSolverPos_LMA (5 poses)" in out
    assert "\nsummary\n" in out and "goals met: " in out
