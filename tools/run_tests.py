#!/usr/bin/env python3
"""Run every RATS test suite; the last line is ``N passed, N failed, N skipped``, the failed suites
and test cases are listed just above it.

Suites are discovered, so a package only has to put its tests in the usual places:

* ``src/*/test/unit/**/test_*.py`` and ``tests/unit/`` — pytest, no ROS master;
* ``tests/system/**/test_*.py`` — pytest suites that start their own lab (each its own master on
  a free port): the install space, RViz;
* ``tests/robustness/**/test_*.py`` — the thesis' robustness protocol on its own lab (kill a
  member, kill one during the handover, kill the core; one repetition each);
* C++ GoogleTest executables registered with CTest (``rats_add_gtest``) — ``ctest -L gtest``;
* ``src/*/test/rostest/*.test`` and ``tests/rostest/*.test`` — one ``rostest`` each; rostest
  starts its own master on a free port, so suites never share a graph.

Every suite runs in its own process group with a wall-clock bound and is ended (the whole
group) when it returns or times out. Results are JUnit XML files under ``test_results/``.
"""
import argparse
import glob
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import threading
import time
import xml.etree.ElementTree as ET

# robustness: one lab, three kill / restart / re-trigger repetitions, each a full tidy-up (~3 min)
SUITE_TIMEOUT_S = {"pytest": 900, "ctest": 600, "rostest": 420, "robustness": 1500}
# the unit tests (no master) in this many pytest processes side by side, whole packages each
UNIT_JOBS = max(1, min(2, os.cpu_count() or 1))


def run_bounded(cmd, timeout, env=None, cwd=None):
    """Run ``cmd`` in a new process group; kill the group on timeout. Returns (rc, timed_out)."""
    proc = subprocess.Popen(cmd, env=env, cwd=cwd, start_new_session=True, stdin=subprocess.DEVNULL)
    timed_out = False
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        timed_out = True
        print("[test] TIMEOUT after %d s: %s" % (timeout, " ".join(cmd)), flush=True)
    finally:
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=5)
                # the leader is gone; give stragglers in the group a moment, then move on
                time.sleep(0.2)
            except subprocess.TimeoutExpired:
                continue
    return proc.returncode, timed_out


FAILED_CASES = []  # (file, "class.name", first line of the message): listed again after the summary


def _failure_text(case):
    bad = case.find("failure")
    bad = bad if bad is not None else case.find("error")
    text = (bad.get("message") or bad.text or "").strip().splitlines()
    return text[0][:200] if text else ""


def junit_counts(paths):
    """(passed, failed, skipped) summed over JUnit XML files (testsuite or testsuites roots)."""
    passed = failed = skipped = 0
    for path in paths:
        try:
            root = ET.parse(path).getroot()
        except (ET.ParseError, OSError):
            failed += 1
            print("[test] unreadable result file %s" % path)
            FAILED_CASES.append((path, "(unreadable result file)", ""))
            continue
        for case in root.iter("testcase"):
            if case.find("failure") is not None or case.find("error") is not None:
                failed += 1
                name = ".".join(n for n in (case.get("classname"), case.get("name")) if n)
                FAILED_CASES.append((path, name, _failure_text(case)))
            elif case.find("skipped") is not None:
                skipped += 1
            else:
                passed += 1
    return passed, failed, skipped


def file_seconds(xml, root):
    """{test file (absolute): seconds} from a previous pytest JUnit XML (xunit2: classname is the
    file's dotted path below ``root``, plus a class name for class-based tests)."""
    try:
        cases = ET.parse(xml).getroot().iter("testcase")
    except (ET.ParseError, OSError):
        return {}
    out = {}
    for case in cases:
        parts = (case.get("classname") or "").split(".")
        for n in range(len(parts), 0, -1):   # the longest prefix that names a file
            f = os.path.join(root, *parts[:n]) + ".py"
            if os.path.exists(f):
                out[f] = out.get(f, 0.0) + float(case.get("time") or 0.0)
                break
    return out


def partition(files, jobs, weight):
    """``files`` in ``jobs`` groups of about equal total ``weight(file)`` (longest first, each to the
    lightest group); a package's files stay in one group (they may share fixtures and data)."""
    packages = {}
    for f in files:
        packages.setdefault(_package_of(f), []).append(f)
    groups = [[] for _ in range(max(1, jobs))]
    load = [0.0] * len(groups)
    for pkg in sorted(packages, key=lambda k: -sum(weight(f) for f in packages[k])):
        i = load.index(min(load))
        groups[i] += packages[pkg]
        load[i] += sum(weight(f) for f in packages[pkg])
    return [sorted(g) for g in groups if g]


def _package_of(path):
    parts = os.path.normpath(path).split(os.sep)
    for key in ("src", "tests"):
        if key in parts:
            i = len(parts) - 1 - parts[::-1].index(key)
            return os.sep.join(parts[:i + 2])
    return os.path.dirname(path)


def gtests_with_sources(build, env):
    """{gtest name: the files of its CMake backtrace} from ctest's JSON listing."""
    listing = subprocess.run(["ctest", "--test-dir", build, "-L", "gtest", "--show-only=json-v1"],
                             capture_output=True, text=True, env=env)
    try:
        data = json.loads(listing.stdout)
    except ValueError:
        return {}
    graph, out = data.get("backtraceGraph", {}), {}
    for test in data.get("tests", []):
        files, node = set(), test.get("backtrace")
        while node is not None:
            entry = graph["nodes"][node]
            files.add(graph["files"][entry["file"]])
            node = entry.get("parent")
        out[test["name"]] = files
    return out


def remove_stale(*paths):
    """Results of an earlier run must not count for this one."""
    for path in paths:
        if os.path.exists(path):
            os.remove(path)


def junit_counts_by_name(path):
    """{testcase name: (passed, failed, skipped)} of one JUnit file (ctest: a case per executable)."""
    out = {}
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError):
        return out
    for case in root.iter("testcase"):
        bad = case.find("failure") is not None or case.find("error") is not None
        out[case.get("name")] = (0, 1, 0) if bad else ((0, 0, 1) if case.find("skipped") is not None else (1, 0, 0))
    return out


class Runner:
    def __init__(self, root, only):
        self.root = root
        self.only = only
        self.results = os.path.join(root, "test_results")
        self.rows = []  # (suite, passed, failed, skipped, seconds, note)
        os.makedirs(self.results, exist_ok=True)
        self.env = dict(os.environ)
        # Keep ROS logs and ~/.ros state of the test run inside test_results/.
        self.env["ROS_HOME"] = os.path.join(self.results, "ros_home")
        self.env.setdefault("ROS_IP", "127.0.0.1")
        self.env.setdefault("ROS_HOSTNAME", "127.0.0.1")
        self.env.pop("ROS_MASTER_URI", None)

    def selected(self, path):
        return not self.only or self.only in os.path.relpath(path, self.root)

    def record(self, suite, counts, seconds, rc, timed_out, expect_results=True):
        passed, failed, skipped = counts
        note = ""
        if timed_out:
            failed += 1
            note = "timed out"
        elif rc not in (0, None) and failed == 0:
            failed += 1  # the runner failed without a failing test case: count it
            note = "runner exit code %s" % rc
        elif expect_results and passed + failed + skipped == 0:
            failed += 1
            note = "no results written"
        self.rows.append((suite, passed, failed, skipped, seconds, note))
        print("[test] %-40s %4d passed %4d failed %4d skipped  %6.1f s %s"
              % (suite, passed, failed, skipped, seconds, note), flush=True)

    # ---- suites ----------------------------------------------------------------------------
    def pytest(self, patterns=("src/*/test/unit/**/test_*.py", "tests/unit/**/test_*.py"),
               suite="pytest (unit, no master)", name="pytest", timeout=SUITE_TIMEOUT_S["pytest"], jobs=1):
        """One pytest run of the matching files, or ``jobs`` runs side by side (the unit tests: no
        master, each pytest uses one core), each on whole packages balanced by the previous run's
        per-file seconds (file size when there is none)."""
        files = sorted(f for p in patterns for f in glob.glob(os.path.join(self.root, p), recursive=True))
        files = [f for f in files if self.selected(f)]
        if not files:
            return
        xml = os.path.join(self.results, name + ".xml")
        before = {}
        for old in [xml] + sorted(glob.glob(os.path.join(self.results, name + ".*.xml"))):
            before.update(file_seconds(old, self.root))
        groups = partition(files, jobs, lambda f: before.get(f, os.path.getsize(f) / 2000.0))
        xmls = [xml] if len(groups) == 1 else ["%s.%d.xml" % (xml[:-4], i) for i in range(len(groups))]
        remove_stale(xml, *glob.glob(os.path.join(self.results, name + ".*.xml")))
        t0 = time.monotonic()
        outcome = [None] * len(groups)

        def one(i):
            cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:dash", "--timeout=300",
                   "--junitxml", xmls[i], "-o", "junit_family=xunit2"] + groups[i]
            outcome[i] = run_bounded(cmd, timeout, env=self.env, cwd=self.root)
        threads = [threading.Thread(target=one, args=(i,), daemon=True) for i in range(len(groups))]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        rcs = [rc for rc, _ in outcome]
        rc = 0 if all(r in (0, 5) for r in rcs) else next(r for r in rcs if r not in (0, 5))
        if all(r == 5 for r in rcs):
            rc = None   # 5: nothing collected
        counts = junit_counts([x for x in xmls if os.path.exists(x)])
        self.record(suite, counts, time.monotonic() - t0, rc, any(t for _, t in outcome))

    def ctest(self):
        build = os.path.join(self.root, "build")
        if not os.path.exists(os.path.join(build, "CTestTestfile.cmake")):
            return
        # --only matches a test name or the path of the CMakeLists.txt that defines the test
        names = [n for n, files in gtests_with_sources(build, self.env).items()
                 if not self.only or self.only in n
                 or any(self.selected(f) for f in files if f.endswith("CMakeLists.txt"))]
        if not names:
            return
        xml = os.path.join(self.results, "ctest.xml")
        gtest_dir = os.path.join(build, "gtest_results")  # rats_add_gtest: one XML per executable
        remove_stale(xml, *[os.path.join(gtest_dir, n + ".xml") for n in names])
        t0 = time.monotonic()
        cmd = ["ctest", "--test-dir", build, "-L", "gtest", "--output-on-failure",
               "--no-tests=ignore", "--timeout", "300", "--output-junit", xml]
        if self.only:
            cmd += ["-R", "^(%s)$" % "|".join(re.escape(n) for n in names)]
        rc, timed_out = run_bounded(cmd, SUITE_TIMEOUT_S["ctest"], env=self.env, cwd=build)
        # count GoogleTest cases where an executable wrote them, else ctest's one case per executable
        per_exe = junit_counts_by_name(xml) if os.path.exists(xml) else {}
        counts = [0, 0, 0]
        for n in names:
            g = os.path.join(gtest_dir, n + ".xml")
            c = junit_counts([g]) if os.path.exists(g) else per_exe.get(n, (0, 1, 0))
            counts = [a + b for a, b in zip(counts, c)]
        self.record("ctest (gtest)", tuple(counts), time.monotonic() - t0, rc, timed_out)

    def rostests(self):
        files = sorted(glob.glob(os.path.join(self.root, "src/*/test/rostest/*.test"))
                       + glob.glob(os.path.join(self.root, "tests/rostest/*.test")))
        for test_file in files:
            if not self.selected(test_file):
                continue
            rel = os.path.relpath(test_file, self.root)
            out = os.path.join(self.results, "rostest", rel.replace("/", "_").replace(".test", ""))
            shutil.rmtree(out, ignore_errors=True)
            os.makedirs(out)
            env = dict(self.env, ROS_TEST_RESULTS_DIR=out)
            t0 = time.monotonic()
            rc, timed_out = run_bounded(["rostest", test_file],
                                        SUITE_TIMEOUT_S["rostest"], env=env, cwd=self.root)
            # rosunit-*.xml: one file per <test> node with its test cases; rostest-*.xml: one case
            # per <test> node (fails too when a node died before writing its own results).
            cases = junit_counts(glob.glob(os.path.join(out, "**", "rosunit-*.xml"), recursive=True))
            nodes = junit_counts(glob.glob(os.path.join(out, "**", "rostest-*.xml"), recursive=True))
            if nodes[1] and not cases[1]:
                cases = (cases[0], nodes[1], cases[2])
            elif not sum(cases):
                cases = nodes
            self.record("rostest " + rel, cases, time.monotonic() - t0, rc, timed_out)

    def run(self):
        t0 = time.monotonic()
        self.pytest(jobs=UNIT_JOBS)
        self.ctest()
        self.rostests()
        self.pytest(("tests/system/**/test_*.py",), "pytest (system, own lab)", "pytest_system")
        self.pytest(("tests/robustness/**/test_*.py",), "pytest (robustness, own lab)", "pytest_robustness",
                    SUITE_TIMEOUT_S["robustness"])
        passed = sum(r[1] for r in self.rows)
        failed = sum(r[2] for r in self.rows)
        skipped = sum(r[3] for r in self.rows)
        print("[test] %d suite(s) in %.0f s; results in %s" % (len(self.rows), time.monotonic() - t0,
                                                             os.path.relpath(self.results, os.getcwd())))
        if not self.rows:
            print("[test] no test suite matched%s" % (" '%s'" % self.only if self.only else ""))
            failed = max(failed, 1)
        # Repeat what failed just above the summary: CI shows only the tail of the output.
        for suite, _, n_failed, _, _, note in self.rows:
            if n_failed:
                print("[test] FAILED suite %s%s" % (suite, " (%s)" % note if note else ""))
        for path, name, text in FAILED_CASES:
            print("[test] FAILED %s: %s  [%s]" % (name, text, os.path.relpath(path, self.root)))
        print("%d passed, %d failed, %d skipped" % (passed, failed, skipped), flush=True)
        return 0 if failed == 0 else 1


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    parser.add_argument("--only", default="", help="run only suites whose path contains this text")
    args = parser.parse_args()
    sys.exit(Runner(os.path.abspath(args.root), args.only).run())


if __name__ == "__main__":
    main()
