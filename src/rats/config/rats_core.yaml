# nodes/rats_core (core.launch loads it; defaults and types: rats.ros_io.core_node.CORE_DEFAULTS). core.launch
# sets ~memory_file and ~handover_module from its args; lab.launch adds the handover's ~negotiation.
lost_after: 5.0               # s (wall) of heartbeat silence before a member is lost; a task using it aborts
bid_timeout: 2.0              # s (wall) the contract net waits for the /<member>/cost bids
connect_timeout: 5.0          # s (wall) a task step waits for a member's action server to connect
