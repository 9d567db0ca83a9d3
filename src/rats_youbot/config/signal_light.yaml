# nodes/signal_light: the light that announces every motion (SPEC §10) - every ~param it reads,
# default and unit (the declaration: rats_youbot.light.LIGHT_DEFAULTS and rats_youbot.ros_io.light's
# LIGHT_TOPIC_DEFAULTS are read from this file). youbot.launch loads it.
blink_time: 5.0               # s (motion time): the yellow blink before an episode
still_time: 2.0               # s (motion time): still this long after the last motion (or warn) → green
joint_speed: 0.01             # rad/s: an arm joint faster than this moves
finger_speed: 0.001           # m/s: a finger faster than this moves
base_speed: 0.002             # m/s (and rad/s for yaw): odometry faster than this moves
wall_timeout: 60.0            # s (wall): bound of one warn's wait
clock_stall: 5.0              # s (wall): the motion clock did not advance (dead simulator)
period: 0.02                  # s (wall): polling period of the waits and the node's tick
joint_states_topics: [/dummy/arm_1/joint_states, /rose/arm_1/joint_states]  # (topics) arms and grippers: a list, or one string of names separated by commas or spaces
odom_topics: [/rose/odom]     # (topics) bases: a list, or one string of names
