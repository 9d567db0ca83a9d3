# nodes/hawk (perception.launch loads it; defaults and types: rats_perception.hawk.DEFAULTS; the member
# runtime's: rats.member_runtime.RUNTIME_DEFAULTS). perception.launch sets ~calibration_file,
# ~use_calibration and ~correction from its args; the detection figures keep the code's defaults.
cloud_topic: /hawk/depth_registered/points   # (topic) the wall camera's organized XYZRGB cloud
map_frame: map                # (frame) positions are written in this frame
n_clouds: 3                   # (count) detections averaged per find_obj
max_clouds: 8                 # (count) clouds searched at most for those detections
cloud_timeout: 10.0           # s (wall) to wait for each fresh cloud (find_obj waits <= max_clouds x this)
tf_timeout: 2.0               # s (wall) to wait for the camera's transform into map_frame
