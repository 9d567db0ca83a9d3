#!/usr/bin/env python3
"""`make bench`: run every bench/*.py in turn (each prints its own figures and ratios against
the named peers) and list which ran and how each ended."""
import argparse
import glob
import os
import subprocess
import sys
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("--only", default="", help="run only benches whose file name contains this")
    args = parser.parse_args()
    benches = [b for b in sorted(glob.glob(os.path.join(args.root, "bench", "*.py")))
               if args.only in os.path.basename(b) and not os.path.basename(b).startswith("_")]
    if not benches:
        print("[bench] no benchmarks in bench/ yet")
        return 0
    rows = []
    for b in benches:
        print("\n[bench] ===== %s =====" % os.path.basename(b), flush=True)
        t0 = time.monotonic()
        try:
            rc = subprocess.run([sys.executable, b], cwd=args.root, timeout=1800).returncode
        except subprocess.TimeoutExpired:
            rc = "timeout"
        rows.append((os.path.basename(b), rc, time.monotonic() - t0))
    print("\n[bench] summary")
    for name, rc, dt in rows:
        print("[bench]   %-28s %-8s %6.1f s" % (name, "ok" if rc == 0 else "FAILED(%s)" % rc, dt))
    return 0 if all(r[1] == 0 for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
