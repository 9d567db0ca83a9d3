# The tidy-up scenario (SPEC §1) as a RATS task file: `rats run tasks/tidy_up.yaml`.
# The object's data (colour, size) must be in the global memory under objects/eraser first
# (the scenario driver writes it from the lab description, as step 1 of the use case).
#
# Steps that exist today: 2. Hawk finds the object and writes its global position; 3. Rose moves
# her arm to candle (Eye's precondition, SPEC §10) and Eye measures the object's top-face centre
# and yaw in rose/arm_link_0. Still to come: Rose's drive to the object (base + localization),
# the pickup, the handover and Dummy's place — appended here when those actions exist.
task: tidy_up
description: find the eraser with the wall camera, then precisely with Rose's gripper camera
steps:
  - name: find
    agent: hawk
    action: find_obj
    params: {object: objects/eraser}
    timeout: 60
    store: scenario/hawk_result
  - name: candle
    agent: rose
    action: candle
    timeout: 60
  - name: near
    agent: eye
    action: find_obj_near
    params: {object: objects/eraser}
    timeout: 60
    store: scenario/eye_result
