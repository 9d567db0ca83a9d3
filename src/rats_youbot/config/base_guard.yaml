# nodes/base_guard (youbot.launch loads it), on Rose's host beside the driver (SPEC §10). The other
# ~params keep their defaults (rats_youbot.base_guard.GUARD_DEFAULTS, nodes/base_guard).
member: rose                  # (member id) whose heartbeat on /rats/heartbeat is watched
robot: rose                   # (name) namespace of cmd_vel and odom: /rose/cmd_vel, /rose/odom
timeout: 1.0                  # s (wall) of heartbeat silence while the base moves before the zero twist
