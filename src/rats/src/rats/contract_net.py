"""Contract net (SPEC §4 market hook): offer an action to every member that has it, collect the
read-only ``cost()`` bids, award the cheapest. Pure Python; the core passes a ``bid`` function
that calls ``/<member>/cost``.
"""
import threading
import time

from rats_msgs.error_codes import ErrorCode

from rats.errors import RatsError


def award(bids):
    """bids: {member: cost or RatsError} → (winner, cost). Ties go to the smaller id.

    RatsError(UNKNOWN_ACTION) with every refusal if no member bid.
    """
    valid = [(float(c), m) for m, c in bids.items() if not isinstance(c, Exception) and c == c and c >= 0]
    if not valid:
        why = "; ".join("%s: %s" % (m, getattr(c, "message", c)) for m, c in sorted(bids.items())) or "no candidates"
        raise RatsError(ErrorCode.UNKNOWN_ACTION, "no member bid (%s)" % why)
    cost, winner = min(valid)
    return winner, cost


def collect_bids(candidates, bid, timeout=2.0):
    """Ask every candidate in parallel: ``bid(member) -> float`` (may raise). {member: cost|error}.

    A candidate that does not answer within ``timeout`` counts as RatsError(TIMEOUT).
    """
    results = {m: RatsError(ErrorCode.TIMEOUT, "no bid within %.1f s" % timeout) for m in candidates}
    lock = threading.Lock()

    def ask(m):
        try:
            c = bid(m)
        except RatsError as e:
            c = e
        except Exception as e:
            c = RatsError(ErrorCode.HARDWARE, "%s: %s" % (type(e).__name__, e))
        with lock:
            results[m] = c

    threads = [threading.Thread(target=ask, args=(m,), daemon=True) for m in candidates]
    for t in threads:
        t.start()
    deadline = time.monotonic() + timeout   # one timeout for the whole round, not per bidder
    for t in threads:
        t.join(max(0.0, deadline - time.monotonic()))
    with lock:
        return dict(results)


def contract(candidates, bid, timeout=2.0):
    """collect + award: (winner, cost, all bids)."""
    bids = collect_bids(candidates, bid, timeout)
    winner, cost = award(bids)
    return winner, cost, bids
