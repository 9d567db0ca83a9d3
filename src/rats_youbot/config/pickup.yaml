# The tasks pickup and place of every arm member (nodes/dummy, nodes/rose): every ~param they read,
# default and unit (the declaration: rats_youbot.pickup.PICKUP_DEFAULTS is read from this file).
# Shared by both arm nodes like rats' member_runtime.yaml; a node's own config/<node>.yaml (loaded
# by youbot.launch) sets what differs (Rose: eye_id, surface_frame; youbot.launch: pipeline).
max_attempts: 10              # (count) measurements / grasps before PICKUP_FAILED
eye_id: ""                    # (member id) with find_obj_near; "" = use the memory position
pickup_spot: [0.25, 0.0]      # m in the arm frame: where a base correction brings the object
grasp_depth: 0.75             # (fraction) of the height the tool point (fingertips) is below the top: 9 of the eraser's 12 mm between the fingers. Half (0.5) let it squeeze out of Rose's fingers as soon as she drove (lab_sim, issue 10); a handover's receiver grips beside the giver's fingers anyway
above: 0.04                   # m: start of the linear approach above the grasp
stable_tolerance: 0.01        # m: two measurements without base motion further apart are not trusted
min_correction: 0.005         # m: smaller base corrections are not driven
call_timeout: 60.0            # s (wall): one call to another member
release_height: 0.002         # m above the surface when place opens
surface_frame: ""             # (frame) of the surface place puts objects on; "" = the arm frame
surface_z: 0.0                # m: the surface height in surface_frame
pipeline: ours                # (name) ours | thesis (the thesis' pickup, rats_youbot.pickup's module doc)
