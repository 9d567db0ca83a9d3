"""Process helpers shared by tools/ and bench/ scripts that start their own ROS graph.

``free_port`` and ``stop_group`` are rats.testing's (one copy for the rostests, tools/ and tests/system/): these
scripts run with the workspace sourced (make test / demo / bench)."""
from rats.testing import free_port, start_group, stop_group  # noqa: F401
