"""Processes a test, a tool or a bench starts, and bounded waits (no ROS master needed).

    from ros_helpers.processes import free_port, start_group, stop_group, wait_until
    proc = start_group(["roslaunch", ...], "/tmp/lab.log")    # own session: stop_group reaches every node
    wait_until(lambda: ready(), 30.0)                          # polls, bounded in wall time
    stop_group(proc)                                           # SIGINT, then SIGTERM, then SIGKILL

``start_group(args, log)`` runs a command in its own process group with its output in ``log``;
``stop_group(proc)`` ends the group, bounded; ``wait_until(pred, timeout)`` polls a condition,
bounded in wall time (and ends early once rospy, if imported, shuts down); ``free_port()`` is a
free loopback TCP port for a private ROS master.
"""
import os
import signal
import socket
import subprocess
import sys
import time


def wait_until(pred, timeout, period=0.01):
    """Poll pred() until true or ``timeout`` wall seconds passed (or rospy shut down); returns the
    last pred() value."""
    deadline = time.monotonic() + timeout
    while True:
        v = pred()
        rospy = sys.modules.get("rospy")
        if v or time.monotonic() > deadline or (rospy is not None and rospy.is_shutdown()):
            return v
        time.sleep(period)


def free_port():
    """A free TCP port on loopback (for a private ROS master)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


_ESCALATION = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)


def start_group(args, log, env=None, append=False):
    """``subprocess.Popen(args)`` in a new session (its own process group, so :func:`stop_group`
    reaches the nodes roslaunch or rosrun start), stdin closed, stdout and stderr into the file
    ``log`` (appended with ``append``)."""
    with open(log, "a" if append else "w") as f:
        return subprocess.Popen(args, stdout=f, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, env=env)


def stop_group(proc, timeout=15.0, first=signal.SIGINT):
    """End a process started in its own session and everything in its group: ``first`` (SIGINT:
    roslaunch and rospy shut down cleanly; SIGKILL: a crash), waiting up to ``timeout`` s, then
    the harder signals after it (SIGTERM, SIGKILL), up to 5 s each. Returns the exit code (None
    if even SIGKILL did not end it within its wait)."""
    wait = float(timeout)
    for sig in _ESCALATION[_ESCALATION.index(first):]:
        if proc.poll() is not None:
            break
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            proc.wait(timeout=wait)
        except subprocess.TimeoutExpired:
            wait = min(wait, 5.0)
    return proc.poll()
