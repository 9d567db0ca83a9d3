# nodes/base_guard, on Rose's host beside the driver (SPEC §10): every ~param it reads, default and
# unit (the declaration: rats_youbot.base_guard.GUARD_DEFAULTS is read from this file). youbot.launch
# loads it. Relative topics resolve inside /<robot>/.
member: rose                  # (member id) whose heartbeat on /rats/heartbeat is watched
timeout: 1.0                  # s (wall) of heartbeat silence while the base moves before the zero twist
moving_speed: 1.0e-4          # m/s or rad/s: a twist component above this = the base moves
period: 0.05                  # s (wall) between checks
robot: rose                   # (name) namespace of cmd_vel and odom: /rose/cmd_vel, /rose/odom
cmd_vel_topic: cmd_vel        # (topic) geometry_msgs/Twist: where the stop goes
odom_topic: odom              # (topic) nav_msgs/Odometry: whether the base moves
