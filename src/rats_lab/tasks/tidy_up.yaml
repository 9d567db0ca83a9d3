# The tidy-up scenario (SPEC §1) as a RATS task file: `rats run tasks/tidy_up.yaml`.
# The object's data (colour, size) must be in the global memory under objects/eraser first
# (the scenario driver writes it from the lab description, as step 1 of the use case).
#
# Steps that exist today: 2. Hawk finds the object and writes its global position.
# Steps 3-6 (Rose drives and picks up with Eye's help, handover, Dummy places) need the
# rats_youbot members; they are appended here when those members exist.
task: tidy_up
description: find the eraser with the wall camera (the rest of the tidy-up needs Rose and Dummy)
steps:
  - name: find
    agent: hawk
    action: find_obj
    params: {object: objects/eraser}
    timeout: 60
    store: scenario/hawk_result
