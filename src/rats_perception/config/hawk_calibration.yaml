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
  measured: [0.958153, 0.717525]
- commanded: [1.45, 0.75]
  measured: [1.4978, 0.71671]
- commanded: [2.0, 0.75]
  measured: [2.047733, 0.718148]
- commanded: [2.55, 0.75]
  measured: [2.589612, 0.722438]
- commanded: [3.1, 0.75]
  measured: [3.100714, 0.726647]
- commanded: [0.9, 1.15]
  measured: [0.959643, 1.112522]
- commanded: [2.0, 1.15]
  measured: [2.052893, 1.113867]
- commanded: [2.55, 1.15]
  measured: [2.594104, 1.115935]
- commanded: [3.1, 1.15]
  measured: [3.10937, 1.114656]
- commanded: [0.9, 1.55]
  measured: [0.967955, 1.504322]
- commanded: [1.45, 1.55]
  measured: [1.511108, 1.506166]
- commanded: [2.0, 1.55]
  measured: [2.057279, 1.511062]
- commanded: [2.55, 1.55]
  measured: [2.596595, 1.507997]
- commanded: [3.1, 1.55]
  measured: [3.112513, 1.50067]
- commanded: [0.9, 1.95]
  measured: [0.977546, 1.891738]
- commanded: [1.45, 1.95]
  measured: [1.515821, 1.899663]
- commanded: [2.0, 1.95]
  measured: [2.059444, 1.901102]
- commanded: [2.55, 1.95]
  measured: [2.595105, 1.89412]
- commanded: [3.1, 1.95]
  measured: [3.113611, 1.880151]
- commanded: [0.9, 2.35]
  measured: [0.98676, 2.278494]
- commanded: [1.45, 2.35]
  measured: [1.52351, 2.288808]
- commanded: [2.0, 2.35]
  measured: [2.062722, 2.290224]
- commanded: [2.55, 2.35]
  measured: [2.592773, 2.282221]
- commanded: [3.1, 2.35]
  measured: [3.109726, 2.264984]
info:
  tool: calibrate_hawk
  spots: 24
  stamp: '2026-12-16T03:49:58Z'
  leave_one_out_m:
    tps: [0.0023, 0.0096]
    thesis: [0.034, 0.0657]
    quadratic: [0.008, 0.0195]
    none: [0.0708, 0.1124]
