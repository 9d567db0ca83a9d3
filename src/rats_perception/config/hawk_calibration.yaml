# Hawk calibration, written by calibrate_hawk (rats_perception.hawk_correction.Calibration):
# per marked spot the commanded map (x, y) and Hawk's uncorrected measurement (m);
# the correction model (~correction: tps | thesis | quadratic | none) is fitted at load.
format: rats_hawk_calibration
version: 2
frame: map
camera:
  center: [2.0, 1.269760749655254]
  axis_x: [1.0, 0.0]
  axis_y: [0.0, -1.0]
spots:
- commanded: [0.9, 0.75]
  measured: [0.955296, 0.718113]
- commanded: [1.45, 0.75]
  measured: [1.497081, 0.717305]
- commanded: [2.0, 0.75]
  measured: [2.047965, 0.71872]
- commanded: [2.55, 0.75]
  measured: [2.589087, 0.722026]
- commanded: [3.1, 0.75]
  measured: [3.101397, 0.72702]
- commanded: [0.9, 1.15]
  measured: [0.959719, 1.112504]
- commanded: [2.0, 1.15]
  measured: [2.052779, 1.11667]
- commanded: [2.55, 1.15]
  measured: [2.595536, 1.117511]
- commanded: [3.1, 1.15]
  measured: [3.110803, 1.113918]
- commanded: [0.9, 1.55]
  measured: [0.966392, 1.505912]
- commanded: [1.45, 1.55]
  measured: [1.50728, 1.51078]
- commanded: [2.0, 1.55]
  measured: [2.058015, 1.513061]
- commanded: [2.55, 1.55]
  measured: [2.596744, 1.508757]
- commanded: [3.1, 1.55]
  measured: [3.115866, 1.498798]
- commanded: [0.9, 1.95]
  measured: [0.97943, 1.893333]
- commanded: [1.45, 1.95]
  measured: [1.516233, 1.900519]
- commanded: [2.0, 1.95]
  measured: [2.0605, 1.903025]
- commanded: [2.55, 1.95]
  measured: [2.596512, 1.894996]
- commanded: [3.1, 1.95]
  measured: [3.112646, 1.884772]
- commanded: [1.45, 2.35]
  measured: [1.522354, 2.283728]
- commanded: [2.0, 2.35]
  measured: [2.061323, 2.284578]
- commanded: [2.55, 2.35]
  measured: [2.594427, 2.276389]
info:
  tool: calibrate_hawk
  spots: 22
  stamp: '2026-12-16T02:25:51Z'
  leave_one_out_m:
    tps: [0.002, 0.0092]
    thesis: [0.0363, 0.063]
    quadratic: [0.0058, 0.0191]
    none: [0.0676, 0.0981]
