# Every arm member's own ~params (nodes/dummy, nodes/rose): its actions' settings, default and unit
# (the declaration: rats_youbot.member.MEMBER_DEFAULTS is read from this file). Shared by both arm
# nodes like rats' member_runtime.yaml, beside arm_driver.yaml (the driver), arm.yaml (the watchers)
# and pickup.yaml; a node's own config/<node>.yaml (loaded by youbot.launch) sets what differs.
lock_timeout: 1.0             # s (wall): another goal holds the arm this long → BUSY
safe_lock_timeout: 30.0       # s (wall): safe_state() waits this long for the arm
approach_distance: 0.04       # m, default of approach
approach_step: 0.005          # m, waypoint spacing
feedback_period: 0.2          # s (wall) between progress messages
projection_tolerance: 0.001   # m / rad: a pose moved more than this by the 5-DOF projection is "projected"
linear_tolerance: 0.001       # m: linear motions (approach, retreat) stay this close to their line between waypoints although the driver's joints are not synchronised (arm.via_points)
require_light: true           # (bool) every motion waits for the signal light's warn (PRECONDITION without it)
light_id: signal_light        # (member id) of the signal light
light_timeout: 60.0           # s (wall): bound of one warn (the blink is 5 s of sim time)
