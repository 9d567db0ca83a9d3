"""Machine-readable bench results (not a bench: files starting with ``_`` are not run).

Every bench prints its human table as before and, for each figure, one line

    BENCH_RESULT {"bench": ..., "figure": ..., "value": ..., "unit": ..., "peer": ...,
                  "peer_value": ..., "ratio": ..., "goal": ..., "met": ..., "conditions": {...}}

which ``tools/run_bench.py`` collects into ``bench/RESULTS.md``. ``ratio`` is whatever the bench
states as its ratio against the peer (a speed-up is peer / ours, an error ratio ours / thesis):
the bench says which in ``ratio_of``. ``goal`` is a short text ("<= 2 us", ">= 100x", "within
x1.5"), ``met`` true / false / null (no goal). NaN and infinities are written as null.

Sizes: ``tools/run_bench.py --quick`` sets ``RATS_BENCH_QUICK=1``; a bench takes its small sizes
from ``sized(full, small)`` so a new bench joins ``--quick`` without changes to the runner.
"""
import json
import math
import os
import sys

TAG = "BENCH_RESULT"
QUICK_ENV = "RATS_BENCH_QUICK"


def quick():
    """True when the runner asked for small sizes (``--quick``)."""
    return os.environ.get(QUICK_ENV, "") not in ("", "0")


def sized(full, small):
    """``small`` under ``--quick``, else ``full`` (use it for argparse defaults)."""
    return small if quick() else full


def _clean(v):
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if hasattr(v, "item") and not isinstance(v, (list, tuple, dict, str)):  # numpy scalars
        return _clean(v.item())
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    return v


def record(bench, figure, value, unit, peer=None, peer_value=None, ratio=None, ratio_of=None, goal=None,
           met=None, **conditions):
    """The result dict of one figure (what ``emit`` prints). ``conditions``: sizes, seeds, modes."""
    return _clean({"bench": bench, "figure": figure, "value": value, "unit": unit, "peer": peer,
                   "peer_value": peer_value, "ratio": ratio, "ratio_of": ratio_of, "goal": goal,
                   "met": None if met is None else bool(met), "conditions": conditions})


def emit(bench, figure, value, unit, stream=None, **kw):
    """Print one ``BENCH_RESULT`` line (see ``record`` for the fields)."""
    line = "%s %s" % (TAG, json.dumps(record(bench, figure, value, unit, **kw), sort_keys=True))
    print(line, file=stream or sys.stdout, flush=True)
    return line


def parse(lines):
    """The result dicts among ``lines`` (text lines); other lines and broken JSON are skipped."""
    out = []
    for line in lines:
        line = line.strip()
        if not line.startswith(TAG + " "):
            continue
        try:
            rec = json.loads(line[len(TAG) + 1:])
        except ValueError:
            continue
        if isinstance(rec, dict) and "figure" in rec:
            out.append(rec)
    return out


class Emitter(object):
    """``emit`` bound to one bench name and common conditions: ``out = Emitter("ik_bench", n=N)``,
    then ``out("figure", value, "unit", peer=..., ...)``."""

    def __init__(self, bench, **conditions):
        self.bench, self.conditions = bench, conditions

    def __call__(self, figure, value, unit, **kw):
        cond = dict(self.conditions)
        cond.update(kw.pop("conditions", {}))
        return emit(self.bench, figure, value, unit, **dict(kw, **cond))
