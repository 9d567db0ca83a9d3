# The arm and gripper watchers of every arm member (nodes/dummy, nodes/rose): every ~param they
# read, default and unit (the declaration: rats_youbot.arm.WATCHER_DEFAULTS and, under gripper/,
# GRIPPER_DEFAULTS are read from this file). Shared by both arm nodes like rats' member_runtime.yaml;
# a node's own config/<node>.yaml (loaded by youbot.launch) sets what differs.
tolerance: 0.01               # rad per joint: reached
sum_sq_tolerance: 1.0e-4      # rad² of Σ Δq²: reached
stall_motion: 0.001           # rad: a joint that moved less than this did not move ...
stall_time: 0.5               # s (motion time) ... for this long = stalled
max_resends: 5                # (count) the same command again when stalled short of the target
settle_time: 0.2              # s (motion time) within tolerance before "reached" (0 = at once)
velocity: 1.5707963267948966  # rad/s of every joint, for the timeout: the arm's limit (youbot_lab_description velocity_limit, SPEC §2: π/2; a unit test keeps the two equal)
timeout_factor: 2.0           # (factor) timeout = factor × max|Δq| / velocity + timeout_margin
timeout_margin: 5.0           # s (motion time)
wall_factor: 3.0              # (factor) wall-clock bound = wall_factor × timeout + wall_margin
wall_margin: 5.0              # s (wall)
clock_stall: 5.0              # s (wall) the motion clock did not advance = simulator dead
state_timeout: 2.0            # s (wall): the newest joint state older than this = driver dead
period: 0.01                  # s (wall) polling period
gripper:                      # ~gripper/<key>: the gripper watcher
  tolerance: 0.0005           # m per finger: reached
  stall_motion: 0.0002        # m: a finger that moved less than this ...
  stall_time: 0.3             # s (motion time) ... did not move: stopped (on the object)
  start_time: 1.0             # s (motion time) fingers that never moved since the command may wait before they count as stopped (the command re-sent every stall_time meanwhile): on a loaded machine the first joint states after a command can lag more than stall_time behind it
  timeout: 5.0                # s (motion time) of one gripper motion
  wall_factor: 3.0            # (factor) wall-clock bound = wall_factor × timeout + wall_margin
  wall_margin: 5.0            # s (wall)
  clock_stall: 5.0            # s (wall) the motion clock did not advance = simulator dead
  state_timeout: 2.0          # s (wall): the newest finger state older than this = driver dead
  period: 0.01                # s (wall) polling period
  holding_min_width: 0.002    # m, both fingers together: closed on something wider = holding
