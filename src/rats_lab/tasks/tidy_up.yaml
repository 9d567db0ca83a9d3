# The tidy-up (SPEC §1) as a RATS task file: `rats run tasks/tidy_up.yaml`.
#
# Before it runs, the global memory needs (the scenario driver `rosrun rats_lab tidy_up` writes
# them from lab_sim's lab.yaml, step 1 of the use case):
#   objects/eraser/color {hsv_min, hsv_max}, objects/eraser/size [l, w, h]   the object's data
#   objects/eraser/target {frame: map, x, y, yaw}                            where Dummy puts it
#   scenario/variant (optional): give | take | rendezvous                    the handover; default give
#
# What the steps write: objects/eraser/position (Hawk's estimate, later the placed pose),
# objects/eraser/local_position (Eye), objects/eraser/held_by, robots/rose/pose, handover/log/<n>,
# handover/grasp/<member>, and each step's result under scenario/<step>_result.
# Failure classes (SPEC §9, rats_lab.scenario.failure_class): find, drive, pickup -> 1
# (PICKUP_FAILED after 10 attempts); the handover's negotiation -> 2 (NEGOTIATION_FAILED); the
# handover -> 3 (HANDOVER_FAILED: the giver keeps the object, both arms in candle); place -> 3.
task: tidy_up
description: find the eraser, fetch it with Rose, hand it to Dummy and put it away on Dummy's table
steps:
  # 2. the wall camera's rough global position (5 cm) -> objects/eraser/position
  - name: find
    agent: hawk
    action: find_obj
    params: {object: objects/eraser}
    timeout: 90
    store: scenario/hawk_result
  # 3. Rose drives (no rotation) so that Hawk's estimate comes to her arm's pickup spot;
  #    the result's odom_error is the thesis' eta
  - name: drive
    agent: rose
    action: drive_to_object
    params: {object: objects/eraser}
    timeout: 240
    store: scenario/drive_result
  # 3.-4. candle, Eye's precise position, base corrections (<= 10 attempts), grasp from 4 cm
  #    above, candle holding it
  - name: pickup
    agent: rose
    action: pickup
    params: {object: objects/eraser}
    timeout: 400
    store: scenario/pickup_result
  # 5. negotiation (Rose drives towards Dummy until her arm reaches the point) and the handover
  - name: handover
    handover: {giver: rose, receiver: dummy, variant: {$ref: scenario/variant, default: give}}
    timeout: 240
  # 6. Dummy puts it down at its target on the table
  - name: place
    agent: dummy
    action: place
    params:
      x: {$ref: objects/eraser/target/x}
      y: {$ref: objects/eraser/target/y}
      yaw: {$ref: objects/eraser/target/yaw}
      frame: map
      object: objects/eraser
    timeout: 120
    store: scenario/place_result
