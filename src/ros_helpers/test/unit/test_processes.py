"""rats.testing.start_group / stop_group: the one process-group start and stop of the tests and
tools (no master)."""
import os
import signal
import sys
import time

from ros_helpers.processes import start_group, stop_group

# a parent and a child in its group, both ignoring SIGINT; the child writes its pid once it does
IGNORE_INT = """
import signal, subprocess, sys
signal.signal(signal.SIGINT, signal.SIG_IGN)
child = subprocess.Popen([sys.executable, "-c", CHILD, sys.argv[1]])
child.wait()
"""
CHILD = """
import os, signal, sys, time
signal.signal(signal.SIGINT, signal.SIG_IGN)
with open(sys.argv[1] + ".tmp", "w") as f:
    f.write(str(os.getpid()))
os.rename(sys.argv[1] + ".tmp", sys.argv[1])
time.sleep(120)
"""


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:   # a zombie (not yet reaped by its parent) counts as gone
        with open("/proc/%d/stat" % pid) as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _wait_file(path, proc, timeout=60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        if os.path.exists(path):
            return int(open(path).read())
        time.sleep(0.05)
    raise AssertionError("the child pid never appeared in %s" % path)


def test_stop_group_escalates_past_an_ignored_sigint_and_ends_the_whole_group(tmp_path):
    pid_file, log = str(tmp_path / "pid"), str(tmp_path / "log")
    proc = start_group([sys.executable, "-c", "CHILD = %r\n%s" % (CHILD, IGNORE_INT), pid_file], log)
    child = _wait_file(pid_file, proc)
    assert os.getpgid(child) == proc.pid            # its own group, the child in it
    code = stop_group(proc, timeout=1.0)             # SIGINT is ignored: SIGTERM (or SIGKILL) ends it
    assert code in (-signal.SIGTERM, -signal.SIGKILL), (code, open(log).read())
    deadline = time.monotonic() + 30.0
    while _alive(child) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not _alive(child)


def test_stop_group_first_signal_and_a_finished_process(tmp_path):
    log = str(tmp_path / "log")
    proc = start_group([sys.executable, "-c", "import time; print('up', flush=True); time.sleep(120)"], log)
    assert stop_group(proc, timeout=30.0, first=signal.SIGKILL) == -signal.SIGKILL
    done = start_group([sys.executable, "-c", "print('bye')"], log, append=True)
    done.wait(60)
    assert stop_group(done) == 0                    # already ended: nothing to signal
    assert "bye" in open(log).read()
