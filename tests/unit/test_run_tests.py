"""The test runner itself: JUnit counting and the wall-clock bound that ends a whole process group."""
import importlib.util
import os
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
spec = importlib.util.spec_from_file_location("run_tests", os.path.join(ROOT, "tools", "run_tests.py"))
run_tests = importlib.util.module_from_spec(spec)
spec.loader.exec_module(run_tests)

XML = """<?xml version="1.0"?><testsuites><testsuite name="s">
<testcase name="a"/><testcase name="b"><failure message="x"/></testcase>
<testcase name="c"><skipped/></testcase><testcase name="d"><error message="y"/></testcase>
</testsuite></testsuites>"""


def test_junit_counts(tmp_path):
    p = tmp_path / "r.xml"
    p.write_text(XML)
    assert run_tests.junit_counts([str(p)]) == (1, 2, 1)
    assert run_tests.junit_counts_by_name(str(p))["b"] == (0, 1, 0)
    bad = tmp_path / "bad.xml"
    bad.write_text("<testsuite")
    assert run_tests.junit_counts([str(bad)]) == (0, 1, 0)   # unreadable results count as a failure


def test_failed_cases_are_listed_after_the_summary(tmp_path, capsys, monkeypatch):
    # CI shows only the tail of the output: the failing cases must be named there
    monkeypatch.setattr(run_tests, "FAILED_CASES", [])
    p = tmp_path / "r.xml"
    p.write_text(XML)
    r = run_tests.Runner(str(tmp_path), "")
    r.record("suite s", run_tests.junit_counts([str(p)]), 0.1, rc=1, timed_out=False)
    monkeypatch.setattr(r, "pytest", lambda *a, **k: None)
    monkeypatch.setattr(r, "ctest", lambda: None)
    monkeypatch.setattr(r, "rostests", lambda: None)
    assert r.run() == 1
    tail = capsys.readouterr().out.strip().splitlines()
    assert tail[-1] == "1 passed, 2 failed, 1 skipped"
    assert any("FAILED suite suite s" in line for line in tail)
    assert any("FAILED b: x" in line for line in tail) and any("FAILED d: y" in line for line in tail)


def test_timeout_ends_the_whole_process_group(tmp_path):
    pidfile = tmp_path / "child.pid"
    # a parent that starts a grandchild and both sleep; the bound must end both
    cmd = ["bash", "-c", "sleep 60 & echo $! > %s; sleep 60" % pidfile]
    t0 = time.monotonic()
    rc, timed_out = run_tests.run_bounded(cmd, timeout=1.0)
    assert timed_out and time.monotonic() - t0 < 20
    child = int(pidfile.read_text())
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and os.path.exists("/proc/%d" % child):
        time.sleep(0.1)
    assert not os.path.exists("/proc/%d" % child) or open("/proc/%d/stat" % child).read().split()[2] == "Z"


def test_runner_counts_a_crashed_runner_as_failed(tmp_path):
    r = run_tests.Runner(str(tmp_path), "")
    r.record("x", (0, 0, 0), 0.1, rc=3, timed_out=False)
    r.record("y", (2, 0, 0), 0.1, rc=0, timed_out=False)
    r.record("z", (0, 0, 0), 0.1, rc=0, timed_out=True)
    assert [row[2] for row in r.rows] == [1, 0, 1]
