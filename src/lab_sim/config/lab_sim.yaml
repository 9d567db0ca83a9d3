# nodes/lab_sim: every ~param the simulator node reads, default and unit (the declaration:
# lab_sim.bridge.PARAM_DEFAULTS is read from this file). sim.launch loads it, then sets ~config,
# ~seed, ~noise, ~real_time_factor, ~gui and the spawn poses from its args; the lab itself (rooms,
# robots, frames, noise, the driver's limits) is the lab file, config/lab.yaml.
config: ""                    # (path) of the lab file; "" = lab_sim's config/lab.yaml
seed: 0                       # (seed) of every noise generator and of random spawns
noise: ""                     # (bool) true | false: noise on or off; "" = lab.yaml's noise.enabled (a launch arg sets it)
real_time_factor: 1.0         # (factor) 1 = real time, 0 = as fast as possible, X = X times real time
gui: false                    # (bool) the pybullet GUI instead of DIRECT
object_x: .nan                # m in map: the object's spawn (with object_y; nan = lab.yaml's)
object_y: .nan                # m in map
object_yaw: .nan              # rad in map (nan = lab.yaml's)
rose_x: .nan                  # m in map: Rose's start (with rose_y; nan = lab.yaml's robots.rose.base)
rose_y: .nan                  # m in map
rose_yaw: .nan                # rad in map (nan = lab.yaml's)
map_frame: ""                 # (frame) "" = lab.yaml's frames (map)
odom_frame: ""                # (frame) "" = lab.yaml's (rose/odom)
base_frame: ""                # (frame) "" = lab.yaml's (rose/base_footprint)
joint_state_rate: 50.0        # Hz (sim time) of joint_states, odom, base/joint_states and ground truth
clock_rate: 50.0              # Hz (sim time) of /clock, at most 250: every use_sim_time node gets each tick (~1.3 % CPU per 100 wall Hz for an idle rospy node); 20 ms is below the RATS loops' polls (10-50 ms wall = 20-150 ms sim at 2-3x)
publish_queued: false         # (bool) true: rospy's queued publishers (a thread per subscriber, a slow reader drops messages) for /clock, the joint states, odom, /tf and ground truth; false: written in the physics loop (~3x cheaper a message under load: no thread hand-over per message per subscriber; a reader that stops reading for longer than its socket buffer holds, some seconds of sim time, pauses the simulation instead of losing messages)
log_throttle: -1.0            # s (wall) between two log lines about the same refused command (< 0: lab.yaml's driver.log_throttle, 5)
