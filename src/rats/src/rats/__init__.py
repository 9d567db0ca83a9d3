"""RATS — Robot Action and Task System (SPEC §4): the framework.

    from rats import Action, Member, RatsError
    from rats.ros_io.member_runtime import run_member     # a member node's main (the ROS side)
    from rats.task import Task, parse_task
    from rats_msgs.error_codes import ErrorCode

``import rats`` stays ROS-free (no rospy, actionlib): the names here are the ones ROS-free code
builds on; everything else is imported from the module that defines it.

Modules (ROS-free): ``protocol`` (JSON envelope), ``memory`` (global memory store), ``action``
(Action, Context, references), ``task`` (serial/parallel/fallback/retry tasks, task files),
``member`` (Member), ``contract_net``, ``core`` (rats_core's logic), ``handover`` (the handover
hook), ``goal_threads`` (a thread per goal, at-most-once answers), ``registration`` (CoreLink:
registration, heartbeat, epoch; its I/O injected), ``inactivity``, ``server_watch``,
``console`` (the ``rats`` CLI's commands), ``toy`` (toy members), ``testing`` (FakeContext).
The ROS side is the subpackage :mod:`rats.ros_io`: ``member_runtime`` (run_member,
MemberRuntime), ``core_node``, ``client`` (RatsClient), ``memory_client`` (CoreMemory),
``master`` (who is alive, the duplicate-id check), ``console``, ``log``, ``tf`` (TfLookup).
"""
from rats_msgs.error_codes import ErrorCode

from rats.action import Action, Context
from rats.errors import RatsError
from rats.member import Member

__all__ = ["Action", "Context", "ErrorCode", "Member", "RatsError"]
