# nodes/lab_sim (sim.launch loads it; defaults and types: lab_sim.bridge.PARAM_DEFAULTS). sim.launch
# sets ~config, ~seed, ~noise, ~real_time_factor, ~gui and the spawn poses from its args; the lab
# itself (rooms, robots, frames, noise, the driver's limits) is the lab file, config/lab.yaml.
joint_state_rate: 50.0        # Hz (sim time) of joint_states, odom, base/joint_states and ground truth
clock_rate: 100.0             # Hz (sim time) of /clock, at most 250: every use_sim_time node gets each tick
log_throttle: -1.0            # s (wall) between two log lines about the same refused command (< 0: lab.yaml's driver.log_throttle)
