"""RATS — Robot Action and Task System (SPEC §4): the framework.

    from rats import Action, Member, RatsError, run_member, Task
    from rats_msgs.error_codes import ErrorCode

Modules: ``protocol`` (JSON envelope), ``memory`` (global memory store), ``action`` (Action,
Context, references), ``task`` (serial/parallel/fallback/retry tasks, task files),
``member`` (Member, run_member), ``client`` (RatsClient), ``contract_net``, ``core``
(rats_core), ``console`` (the ``rats`` CLI), ``testing`` (FakeContext, start_group/stop_group).
A member's ROS side: ``member_runtime`` (MemberRuntime, main) from ``goal_threads``,
``memory_client`` (CoreMemory), ``registration`` (CoreLink: registration, heartbeat, epoch) and
``inactivity``. Shared by every package: ``transforms`` (quaternion / rpy / matrix, ROS-free),
``params`` (the typed ~param loader), ``ros_io`` (TfLookup, rospy logging).
"""
from rats_msgs.error_codes import ErrorCode  # noqa: F401

from rats.action import Action, Context  # noqa: F401
from rats.errors import RatsError  # noqa: F401
from rats.member import Member, run_member  # noqa: F401


def __getattr__(name):  # lazy: keeps `import rats` light
    if name in ("Task", "parse_task", "load_task_text"):
        from rats import task
        return getattr(task, name)
    if name == "RatsClient":
        from rats.client import RatsClient
        return RatsClient
    raise AttributeError(name)
