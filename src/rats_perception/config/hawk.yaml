# nodes/hawk: the wall camera member - every ~param it reads, default and unit (the declaration:
# rats_perception.hawk.DEFAULTS is read from this file; the member runtime's own parameters are
# declared by rats). perception.launch loads it, then sets ~calibration_file, ~use_calibration and
# ~correction from its args.
cloud_topic: /hawk/depth_registered/points   # (topic) the wall camera's organized XYZRGB cloud
map_frame: map                # (frame) positions are written in this frame
n_clouds: 3                   # (count) detections averaged per find_obj
max_clouds: 8                 # (count) clouds searched at most for those detections (far away, noise can hide it in one)
cloud_timeout: 10.0           # s (wall) to wait for each fresh cloud; the first one missing -> TIMEOUT, a later one ends the search (find_obj waits <= max_clouds x this)
tf_timeout: 2.0               # s (wall) to wait for the camera's transform into map_frame
plane_threshold: 0.005        # m, floor RANSAC (SPEC §7)
cluster_tolerance: 0.02       # m: points lie ~5 mm apart at 2.5 m, with ~1 cm depth noise
min_points: 10                # (count) the eraser at 3 m: ~35 pixels, half of them lost in the floor band
match_tolerance: 0.3          # (ratio) relative size tolerance
match_abs_tolerance: 0.012    # m, size slack for depth noise at range
calibration_file: ""          # (path) Hawk's calibration; "" = <package>/config/hawk_calibration.yaml
correction: ""                # (model) tps | thesis | quadratic | none (rats_perception.hawk_correction.MODELS); "" = hawk_correction.DEFAULT_MODEL
use_calibration: true         # (bool) false = correction none
