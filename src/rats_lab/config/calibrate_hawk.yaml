# nodes/calibrate_hawk: every ~param of Hawk's calibration in the lab besides Hawk's own
# (config/hawk.yaml of rats_perception) and the spot checks (rats_perception.calibration.CHECKS,
# overridable as ~max_offset, ~max_spread, ~occlusion_margin, ~view_cone_deg); the declaration:
# rats_lab.ros_io.CALIBRATE_HAWK_DEFAULTS is read from this file.
n_clouds: 3                   # (count) clouds measured per spot
settle: 0.5                   # s (sim time) after each placement before measuring
output: ""                    # (path) the calibration file to write; "" = Hawk's calibration_file
lab_config: ""                # (path) lab.yaml for the object's colour and size; "" = color and size below
color: {hsv_min: [310.0, 0.45, 0.55], hsv_max: [350.0, 1.0, 1.0]}   # (hsv) the object's colour range (the eraser)
size: [0.060, 0.018, 0.012]   # m, the object's size (the eraser)
