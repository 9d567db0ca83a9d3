"""The ROS side of rats (rospy, actionlib, rosgraph, tf2): every module that talks to ROS.

The rest of ``rats`` is ROS-free (unit-tested without a master); these modules wire it to ROS:

* :mod:`rats.ros_io.member_runtime` — :func:`run_member`, a member's whole main, and
  :class:`MemberRuntime` (action server, bid service, registration, heartbeat, inactivity).
* :mod:`rats.ros_io.core_node` — the ``rats_core`` node around :class:`rats.core.Core`.
* :mod:`rats.ros_io.client` — :class:`RatsClient`, calls a member's action over actionlib.
* :mod:`rats.ros_io.memory_client` — :class:`CoreMemory`, the global memory from any node.
* :mod:`rats.ros_io.master` — who is alive (the master, a node's XML-RPC) and the duplicate-id check.
* :mod:`rats.ros_io.console` — the ``rats`` console's ROS I/O (the commands: :mod:`rats.console`).
* :mod:`rats.ros_io.log` — rospy logging for members and the core.
* :mod:`rats.ros_io.tf` — :class:`TfLookup`, the tf lookup of every package's ROS side.
"""
