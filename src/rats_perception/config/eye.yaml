# nodes/eye: Rose's gripper camera member - every ~param it reads, default and unit (the
# declaration: rats_perception.eye.DEFAULTS is read from this file; the member runtime's own
# parameters are declared by rats). perception.launch loads it.
cloud_topic: /rose/eye/depth_registered/points   # (topic) the gripper camera's organized XYZRGB cloud
local_frame: rose/arm_link_0  # (frame) "local" of find_obj_near's result: Rose's arm base (SPEC §10)
base_frame: rose/base_footprint   # (frame) the floor under Rose, for the candle check
camera_frame: rose/eye_rgb_optical_frame   # (frame) the camera's optical frame
min_height: 0.75              # m, the camera at least this high above base_frame (candle ~0.86, fold ~0.62)
max_tilt_deg: 30.0            # deg, the optical axis at most this far from straight down (candle ~12 deg)
cloud_timeout: 10.0           # s (wall) to wait for a frame captured after the request
tf_timeout: 2.0               # s (wall) to wait for a transform
plane_threshold: 0.005        # m, the floor plane's RANSAC distance
cluster_tolerance: 0.01       # m, Euclidean clustering distance (points ~1.5 mm apart at 0.9 m)
min_points: 30                # (count) smallest cluster taken as an object
match_tolerance: 0.3          # (ratio) relative size tolerance
match_abs_tolerance: 0.004    # m, size slack for depth noise at close range
keep_subscribed: false        # (bool) true: receive continuously (the thesis' receiver thread)
