"""Small shared helpers at the bottom of the workspace (no RATS notion, no ROS master needed):
:mod:`ros_helpers.transforms`, :mod:`ros_helpers.params`, :mod:`ros_helpers.clouds`,
:mod:`ros_helpers.processes`."""
