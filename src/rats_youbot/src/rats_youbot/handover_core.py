"""``~handover_module`` of rats_core: importing it makes the youBot handover
(:class:`rats_youbot.handover.YoubotHandover`: negotiation + give / take / rendezvous) the core's
``handover`` task step, and the task check requires its member actions."""
from rats_youbot.handover import register

STEP = register()
