"""``~handover_module`` of rats_core: importing it makes the youBot handover
(:class:`rats_youbot.handover.YoubotHandover`: negotiation + give / take / rendezvous) the core's
``handover`` task step, configured by the core's ``~handover/<key>`` params and logging on
rosconsole, and the task check requires its member actions."""
from rats_youbot.handover import register
from rats_youbot.ros_io.handover import core_config, rosconsole

STEP = register(config=core_config, log=rosconsole)
