"""Process helpers shared by tools/ and bench/ scripts that start their own ROS graph.

``stop_group`` is rats.testing's (one copy for the rostests, tools/ and tests/system/): these
scripts run with the workspace sourced (make test / demo / bench)."""
import socket

from rats.testing import start_group, stop_group  # noqa: F401


def free_port():
    """A free TCP port on loopback (for a private ROS master)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
