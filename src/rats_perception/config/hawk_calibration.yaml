# Hawk calibration, written by calibrate_hawk (rats_perception.hawk_correction.Calibration):
# per marked spot the commanded map (x, y) and Hawk's uncorrected measurement (m);
# the correction model (~correction: tps | thesis | quadratic | none) is fitted at load.
format: rats_hawk_calibration
version: 2
frame: map
camera:
  center: [2.0, 1.2697607496552543]
  axis_x: [1.0, 0.0]
  axis_y: [-0.0, -1.0]
spots:
- commanded: [0.9, 0.75]
  measured: [0.973552, 0.711331]
- commanded: [1.45, 0.75]
  measured: [1.505969, 0.710525]
- commanded: [2.0, 0.75]
  measured: [2.055809, 0.713568]
- commanded: [2.55, 0.75]
  measured: [2.598699, 0.717049]
- commanded: [3.1, 0.75]
  measured: [3.111475, 0.719268]
- commanded: [0.9, 1.15]
  measured: [0.975216, 1.104062]
- commanded: [2.0, 1.15]
  measured: [2.068899, 1.113136]
- commanded: [2.55, 1.15]
  measured: [2.60893, 1.114887]
- commanded: [3.1, 1.15]
  measured: [3.122977, 1.110432]
- commanded: [0.9, 1.55]
  measured: [0.980529, 1.500646]
- commanded: [1.45, 1.55]
  measured: [1.522101, 1.509886]
- commanded: [2.0, 1.55]
  measured: [2.069698, 1.500888]
- commanded: [2.55, 1.55]
  measured: [2.612738, 1.503475]
- commanded: [3.1, 1.55]
  measured: [3.123458, 1.490507]
- commanded: [0.9, 1.95]
  measured: [0.98856, 1.885962]
- commanded: [1.45, 1.95]
  measured: [1.52512, 1.894683]
- commanded: [2.0, 1.95]
  measured: [2.070422, 1.891903]
- commanded: [2.55, 1.95]
  measured: [2.606469, 1.890761]
- commanded: [3.1, 1.95]
  measured: [3.119565, 1.877155]
- commanded: [0.9, 2.35]
  measured: [1.000732, 2.270675]
- commanded: [1.45, 2.35]
  measured: [1.537613, 2.270859]
- commanded: [2.0, 2.35]
  measured: [2.073379, 2.262662]
- commanded: [2.55, 2.35]
  measured: [2.607192, 2.266047]
- commanded: [3.1, 2.35]
  measured: [3.117152, 2.26216]
info:
  tool: calibrate_hawk
  how: 'against lab_sim: roslaunch lab_sim sim.launch seed:=1000 noise:=true, then rosrun rats_lab
    calibrate_hawk; the eraser put on each mark by hand (/lab_sim/place_object_by_hand, a few mm
    off), so the runs (other seeds) see the field drifted from this one'
  spots: 24
  stamp: '2026-12-21T18:31:25Z'
  skipped:
  - spot: [1.45, 1.15]
    reason: 'occluded: the depth along the ray ends at 2.29 m, 21 cm before the spot
      (2.50 m away)'
  leave_one_out_m:
    tps: [0.0051, 0.0094]
    thesis: [0.0366, 0.0727]
    quadratic: [0.0077, 0.02]
    none: [0.0828, 0.1282]
