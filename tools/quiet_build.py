#!/usr/bin/env python3
"""Keep `make build` readable: the whole catkin_make log goes to build/build.log; the terminal
shows compiler/CMake errors and warnings and the context of a failure."""
import collections
import os
import re
import sys
import time

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
log_path = os.path.join(root, "build", "build.log")
os.makedirs(os.path.dirname(log_path), exist_ok=True)
interesting = re.compile(r"(error|warning:|CMake Error|CMake Warning|failed|\*\*\*)", re.IGNORECASE)
tail = collections.deque(maxlen=30)
shown = 0
t0 = time.monotonic()
with open(log_path, "w") as log:
    for line in sys.stdin:
        log.write(line)
        tail.append(line)
        if interesting.search(line) and shown < 200:
            sys.stdout.write(line)
            shown += 1
        if "Invoking" in line and "failed" in line:
            sys.stdout.write("---- last lines of the build log ----\n" + "".join(tail))
print("[build] catkin_make finished in %.0f s (full log: %s)" % (time.monotonic() - t0, os.path.relpath(log_path, os.getcwd())))
