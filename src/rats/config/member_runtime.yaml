# Every RATS member node's runtime parameters (rats.ros_io.member_runtime.RUNTIME_DEFAULTS is read
# from this file), beside the member's own config/<node>.yaml: ~inactivity_timeout etc. on any
# member node (hawk, eye, dummy, rose, signal_light, toy_member).
inactivity_timeout: 60.0      # s (wall) without a goal before the member goes to its safe state (0 = never)
core_timeout: 5.0             # s (wall) of core silence before the member counts the core as lost (the protocol's rats.names.LOST_AFTER_S)
heartbeat_period: 1.0         # s (wall) between the member's heartbeats (the protocol's rats.names.HEARTBEAT_PERIOD_S)
status_list_timeout: 0.5      # s (wall) a goal's status is kept after its end for late clients
