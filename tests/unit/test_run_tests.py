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


def test_unit_tests_split_into_balanced_groups_of_whole_packages(tmp_path):
    root = tmp_path
    files = []
    for pkg, names in (("src/a/test/unit", ["test_1.py", "test_2.py"]), ("src/b/test/unit", ["test_3.py"]),
                       ("src/c/test/unit", ["test_4.py"]), ("tests/unit", ["test_5.py"])):
        d = root / pkg
        d.mkdir(parents=True)
        for n in names:
            (d / n).write_text("def test_x():\n    pass\n")
            files.append(str(d / n))
    xml = root / "prev.xml"
    xml.write_text('<testsuites><testsuite name="s">'
                   '<testcase classname="src.a.test.unit.test_1" name="t" time="50"/>'
                   '<testcase classname="src.a.test.unit.test_2.TestK" name="t" time="10"/>'
                   '<testcase classname="src.b.test.unit.test_3" name="t" time="40"/>'
                   '<testcase classname="src.c.test.unit.test_4" name="t" time="15"/>'
                   '<testcase classname="tests.unit.test_5" name="t" time="5"/></testsuite></testsuites>')
    secs = run_tests.file_seconds(str(xml), str(root))
    assert secs[files[0]] == 50 and secs[files[1]] == 10 and secs[files[4]] == 5
    groups = run_tests.partition(files, 2, lambda f: secs.get(f, 0.0))
    assert sorted(f for g in groups for f in g) == sorted(files)        # every file once
    assert [f for f in files[:2] if f in groups[0]] in ([], files[:2])   # a package stays together
    loads = sorted(sum(secs[f] for f in g) for g in groups)
    assert loads == [60, 60]                                             # a: 60 | b + c + tests: 60
    assert run_tests.partition(files, 1, lambda f: 1.0) == [sorted(files)]


def test_split_unit_run_counts_every_group(tmp_path, monkeypatch):
    monkeypatch.setattr(run_tests, "FAILED_CASES", [])
    for pkg, name, body in (("src/a/test/unit", "test_ok.py", "def test_ok():\n    pass\n"),
                            ("src/b/test/unit", "test_bad.py", "def test_bad():\n    assert False\n")):
        d = tmp_path / pkg
        d.mkdir(parents=True)
        (d / name).write_text(body)
    r = run_tests.Runner(str(tmp_path), "")
    r.pytest(jobs=2)
    assert r.rows[-1][1:4] == (1, 1, 0), r.rows
