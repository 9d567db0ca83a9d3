"""Process helpers shared by tools/ and bench/ scripts that start their own ROS graph."""
import os
import signal
import socket
import subprocess


def free_port():
    """A free TCP port on loopback (for a private ROS master)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def stop_group(proc, timeout=15.0):
    """End a process started with start_new_session=True and everything in its group:
    SIGINT (roslaunch shuts its nodes down cleanly), then SIGTERM, then SIGKILL."""
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        if proc.poll() is not None:
            return
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            continue
