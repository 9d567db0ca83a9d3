"""Names fixed by SPEC §3/§10 (topics, services, timeouts)."""
import re

CORE_NODE = "rats_core"
REGISTER = "/rats_core/register"
UNREGISTER = "/rats_core/unregister"
MEMORY_GET = "/rats_core/memory/get"
MEMORY_SET = "/rats_core/memory/set"
MEMORY_DELETE = "/rats_core/memory/delete"
MEMORY_LIST = "/rats_core/memory/list"
MEMORY_CHANGES = "/rats_core/memory/changes"
EPOCH = "/rats_core/epoch"
PROGRESS = "/rats_core/progress"       # std_msgs/String JSON: task progress (rats watch)
HEARTBEAT = "/rats/heartbeat"
HEARTBEAT_PERIOD_S = 1.0               # wall time
LOST_AFTER_S = 5.0                     # silent this long = lost (wall time)
PING_GRACE_S = 60.0                    # a silent core that answers pings counts as there this long at most
ID_RE = re.compile(r"^[a-z][a-z0-9_]*$")


def action_ns(member_id):
    return "/%s/rats" % member_id


def cost_service(member_id):
    return "/%s/cost" % member_id
