# nodes/rats_core: every ~param the core reads, default and unit (the declaration:
# rats.ros_io.core_node.CORE_DEFAULTS is read from this file). core.launch loads it and sets
# ~memory_file, ~handover_module and ~lost_after from its args; the handover module it loads reads
# its own ~handover/... parameters, declared by the package that provides it (lab.launch).
memory_file: ""               # (path) the global memory's file; "" = $ROS_HOME/rats/memory.json
lost_after: 5.0               # s (wall) of heartbeat silence before a member is lost; a task using it aborts (the protocol's rats.names.LOST_AFTER_S)
bid_timeout: 2.0              # s (wall) the contract net waits for the /<member>/cost bids
connect_timeout: 5.0          # s (wall) a task step waits for a member's action server to connect
handover_module: ""           # (module) Python module of the handover step; "" = rats.handover's stub
