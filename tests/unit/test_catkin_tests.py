"""Every suite `make test` runs is registered with catkin (issue 13), so `catkin_make run_tests &&
catkin_test_results` runs the same ones: one run_tests target per pytest directory, rostest file
and GoogleTest executable that tools/run_tests.py discovers — and a registered target really runs
and writes results catkin_test_results reads."""
import glob
import importlib.util
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(ROOT, "build")
spec = importlib.util.spec_from_file_location("run_tests", os.path.join(ROOT, "tools", "run_tests.py"))
run_tests = importlib.util.module_from_spec(spec)
spec.loader.exec_module(run_tests)



@pytest.fixture(autouse=True, scope="module")
def configured_build():
    """``make test`` builds first; run alone on a tree that was never built, the tests fail with
    this message instead of passing unseen."""
    assert os.path.exists(os.path.join(BUILD, "Makefile")), "build/ is not configured: run `make build` first"


def registered_targets():
    out = subprocess.run(["make", "-C", BUILD, "help"], capture_output=True, text=True, timeout=120).stdout
    return {line.split()[-1] for line in out.splitlines() if line.startswith("... run_tests_")}


def expected_targets():
    """run_tests_<project>_<type>_<name> for every suite tools/run_tests.py finds."""
    out = set()
    for d in glob.glob(os.path.join(ROOT, "src", "*", "test", "unit")):
        out.add("run_tests_%s_pytest_unit" % d.split(os.sep)[-3])
    for f in glob.glob(os.path.join(ROOT, "src", "*", "test", "rostest", "*.test")):
        out.add("run_tests_%s_rostest_test_rostest_%s" % (f.split(os.sep)[-4], os.path.basename(f)))
    for name, files in run_tests.gtests_with_sources(BUILD, dict(os.environ)).items():
        pkgs = {os.path.basename(os.path.dirname(f)) for f in files
                if f.endswith("CMakeLists.txt") and os.sep + "src" + os.sep in f}
        assert len(pkgs) == 1, (name, files)
        out.add("run_tests_%s_gtest_%s" % (pkgs.pop(), name))
    for kind in ("unit", "system", "robustness"):
        if glob.glob(os.path.join(ROOT, "tests", kind, "test_*.py")):
            out.add("run_tests_Project_pytest_workspace_%s" % kind)
    return out


def test_every_suite_of_make_test_is_a_catkin_run_tests_target():
    expected, registered = expected_targets(), registered_targets()
    assert len(expected) > 20  # the discovery found the workspace's suites
    missing = sorted(expected - registered)
    assert not missing, "not registered with catkin (rats_add_package_tests / rats_add_gtest): %s" % missing


def test_a_registered_suite_runs_and_catkin_test_results_reads_it():
    results = os.path.join(BUILD, "test_results", "rats_msgs")
    for old in glob.glob(os.path.join(results, "pytest-unit.xml")):
        os.remove(old)
    proc = subprocess.run(["make", "-C", BUILD, "run_tests_rats_msgs_pytest_unit"], capture_output=True,
                          text=True, timeout=240)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    xml = os.path.join(results, "pytest-unit.xml")
    assert os.path.exists(xml), proc.stdout[-3000:]
    passed, failed, _ = run_tests.junit_counts([xml])
    assert passed > 0 and failed == 0
    summary = subprocess.run(["catkin_test_results", results], capture_output=True, text=True, timeout=60)
    assert summary.returncode == 0, summary.stdout + summary.stderr
    assert "0 errors, 0 failures" in summary.stdout
