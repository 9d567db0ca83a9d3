# The thesis' table 4 ("Messwerte der Testphase", appendix C), transcribed from
# seed/000_0a772a0e1ff003f5.txt: 24 system-test runs, 4 per equivalence class of base motion
# (short < 0.5 m along the named base axis, long > 0.5 m; an axis not named does not move).
#   gamma: Hawk (wall camera) error [x, y] in cm
#   eta:   odometry minus laser position [x, y] in cm (x > 0: odometry ahead; y < 0: behind)
#   k:     correction attempts (">10" = 11), j: negotiation rounds (null = not reached)
#   iota:  handover accuracy in cm ("<1cm" = 0.5, null = not reached)
#   result: ok | fail1 (pickup aborted) | fail2 (negotiation exceeded) | fail3 (wrong handover)
# Other figures the thesis gives without a table (used as references by bench/fidelity.py):
references:
  eye_goal_mm: 5.0          # near-field detection goal (5.1.3, 8: "fünf Millimeter")
  hawk_goal_cm: 5.0         # wall camera goal
  laser_note: "laser localization still off by several centimetres (7.3); no figure"
classes: [X-short, X-long, X-short+Y-short, X-long+Y-short, X-short+Y-long, X-long+Y-long]
runs:
  - {run: 1,  class: X-short,         gamma: [2.2, 1.6],  eta: [3.2, -0.4],   k: 0,  j: 2,    iota: 0.5, result: ok}
  - {run: 2,  class: X-short,         gamma: [-2.1, 1.3], eta: [4.1, -0.3],   k: 0,  j: 4,    iota: 0.5, result: ok}
  - {run: 3,  class: X-short,         gamma: [1.4, 2.2],  eta: [3.5, -0.5],   k: 0,  j: 2,    iota: 0.5, result: ok}
  - {run: 4,  class: X-short,         gamma: [2.3, -2.1], eta: [3.7, -0.3],   k: 0,  j: 2,    iota: 0.5, result: ok}
  - {run: 5,  class: X-long,          gamma: [-1.6, 1.8], eta: [5.2, -0.7],   k: 1,  j: 2,    iota: 0.5, result: ok}
  - {run: 6,  class: X-long,          gamma: [1.4, 1.4],  eta: [6.1, -0.8],   k: 1,  j: 3,    iota: 0.5, result: ok}
  - {run: 7,  class: X-long,          gamma: [1.3, -2.2], eta: [7.2, -0.8],   k: 0,  j: 2,    iota: 0.5, result: ok}
  - {run: 8,  class: X-long,          gamma: [5.4, 1.3],  eta: [6.8, -0.5],   k: 1,  j: 2,    iota: 0.5, result: ok}
  - {run: 9,  class: X-short+Y-short, gamma: [2.1, -1.5], eta: [10.4, -4.8],  k: 11, j: null, iota: null, result: fail1}
  - {run: 10, class: X-short+Y-short, gamma: [1.2, 3.8],  eta: [4.2, -7.4],   k: 1,  j: 3,    iota: 0.5, result: ok}
  - {run: 11, class: X-short+Y-short, gamma: [-2.4, 4.2], eta: [3.7, -6.3],   k: 2,  j: 4,    iota: 0.5, result: ok}
  - {run: 12, class: X-short+Y-short, gamma: [-3.2, -2.1], eta: [6.1, -4.2],  k: 1,  j: 2,    iota: 3.2, result: fail3}
  - {run: 13, class: X-long+Y-short,  gamma: [-4.1, -2.8], eta: [3.8, -7.2],  k: 1,  j: 3,    iota: 4.2, result: fail3}
  - {run: 14, class: X-long+Y-short,  gamma: [7.2, 1.2],  eta: [9.4, -4.8],   k: 2,  j: 4,    iota: 4.5, result: fail3}
  - {run: 15, class: X-long+Y-short,  gamma: [-1.4, 8.1], eta: [6.2, -5.5],   k: 2,  j: 3,    iota: 0.5, result: ok}
  - {run: 16, class: X-long+Y-short,  gamma: [2.4, 1.3],  eta: [-1.2, -4.2],  k: 2,  j: 3,    iota: 0.5, result: ok}
  - {run: 17, class: X-short+Y-long,  gamma: [1.2, -3.4], eta: [5.4, -22.8],  k: 11, j: null, iota: null, result: fail1}
  - {run: 18, class: X-short+Y-long,  gamma: [3.8, 2.1],  eta: [3.2, -17.2],  k: 2,  j: 11,   iota: null, result: fail2}
  - {run: 19, class: X-short+Y-long,  gamma: [2.5, 2.4],  eta: [1.6, -20.1],  k: 1,  j: 7,    iota: 0.5, result: ok}
  - {run: 20, class: X-short+Y-long,  gamma: [1.6, 2.7],  eta: [4.2, -19.8],  k: 2,  j: 8,    iota: 4.2, result: fail3}
  - {run: 21, class: X-long+Y-long,   gamma: [3.2, -1.7], eta: [3.8, -21.2],  k: 1,  j: 6,    iota: 5.6, result: fail3}
  - {run: 22, class: X-long+Y-long,   gamma: [2.4, 2.1],  eta: [2.8, -18.4],  k: 2,  j: 5,    iota: 0.5, result: ok}
  - {run: 23, class: X-long+Y-long,   gamma: [-3.3, 1.6], eta: [2.8, -31.4],  k: 11, j: null, iota: null, result: fail1}
  - {run: 24, class: X-long+Y-long,   gamma: [2.7, 1.8],  eta: [3.1, -16.1],  k: 2,  j: 8,    iota: 6.2, result: fail3}
