# nodes/eye (perception.launch loads it; defaults and types: rats_perception.eye.DEFAULTS; the member
# runtime's: rats.member_runtime.RUNTIME_DEFAULTS). The detection figures keep the code's defaults.
cloud_topic: /rose/eye/depth_registered/points   # (topic) the gripper camera's organized XYZRGB cloud
local_frame: rose/arm_link_0  # (frame) "local" of find_obj_near's result: Rose's arm base (SPEC §10)
base_frame: rose/base_footprint   # (frame) the floor under Rose, for the candle check
camera_frame: rose/eye_rgb_optical_frame   # (frame) the camera's optical frame
min_height: 0.75              # m, the camera at least this high above base_frame (candle ~0.86, fold ~0.62)
max_tilt_deg: 30.0            # deg, the optical axis at most this far from straight down (candle ~12 deg)
cloud_timeout: 10.0           # s (wall) to wait for a frame captured after the request
tf_timeout: 2.0               # s (wall) to wait for a transform
