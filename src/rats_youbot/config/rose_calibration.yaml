# Rose's localization calibration, written by `rosrun rats_lab calibrate_rose`
# (rats_lab.ros_io.calibrate_rose, estimator rats_youbot.laser_calibration). youbot.launch loads it
# into rose's private namespace, so `localization` overrides rats_youbot.localization's defaults:
#   range_sigma_rel     1 (relative): laser range noise sigma / range          (measured)
#   scan_bias_sigma     m: sigma of a range offset common to a whole scan      (measured)
#   init_sigma_xy       m: 1 sigma per axis of Rose's start pose               (stated: the operator's
#                       tape-measure accuracy when putting Rose on her start mark; ~placement_sigma_xy)
#   init_sigma_yaw_deg  deg: 1 sigma of her start yaw                          (stated; ~placement_sigma_yaw_deg)
# measured = Rose standing still at her start, the scan-to-scan spread of every steady beam;
# nothing here is read from the simulator's configuration.
localization:
  range_sigma_rel: 0.00996
  scan_bias_sigma: 0.01948
  init_sigma_xy: 0.03
  init_sigma_yaw_deg: 3.0
calibration_info:
  tool: calibrate_rose
  date: 2026-12-21 18:30 UTC
  how: 'Rose still at her start, 200 scans on /rose/scan (rose/laser_link); against
    lab_sim: roslaunch lab_sim sim.launch seed:=1000 noise:=true (Rose put on her
    start mark by hand, as lab_sim does), nothing else running'
  scans: 200
  beams: 671
