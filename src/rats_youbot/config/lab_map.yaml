# Rose's map of the lab (RATS side; what a real robot would be given, not lab_sim's internals).
# Frame `map` (SPEC §2, §10): origin on the floor in the corner of the north (window) wall (y = 0)
# and the east wall (x = 0); +x along the north wall, +y into the room. Metres, radians.
# Kept in step with lab_sim/config/lab.yaml by rats_youbot/test/unit/test_base_map.py.
frame: map
room:
  size: [5.0, 4.0]            # x, y: inner faces of the east (x = 0), west, north (y = 0), south walls
  # window recesses (radiator niches) in the north wall at the laser's height: they are part of
  # the map, so the localization knows which laser points lie 0.15 m behind the wall's face
  recesses:
    - {x: [1.0, 2.0], depth: 0.15}
    - {x: [3.0, 4.0], depth: 0.15}
# obstacles Rose's footprint must not enter (axis-aligned rectangles: centre, size)
obstacles:
  - {name: table, center: [2.0, 3.55], size: [0.8, 0.6]}
rose:
  start: [1.6, 1.2, 3.141592653589793]   # x, y, yaw of rose/base_footprint where odometry starts
  footprint: [0.60, 0.396]               # m, the sensor plate (length along base x, width along base y)
