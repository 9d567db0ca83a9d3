# nodes/rose (youbot.launch loads it): Rose's arm and base. Every other ~param keeps its default in
# the code (rats_youbot.ros_io.arm.read_params, ros_io.base.read_base_params; rats.ros_io.member_runtime.RUNTIME_DEFAULTS).
robot: rose                   # (name) robot namespace: /rose/arm_1/..., /rose/cmd_vel, /rose/odom, /rose/scan
eye_id: eye                   # (member id) pickup measures the object with this member's find_obj_near
surface_frame: map            # (frame) place puts objects on the floor: map, z = surface_z (0 m)
heartbeat_period: 0.25        # s (wall): base_guard stops the base after 1 s without a heartbeat, so
                              # beat 4 times as often as the framework's 1 s that load jitter never trips it
drive_accept: 0.10            # m: drive_to_object (each leg) and pickup's base correction take a drive whose estimate
                              # ends this close to its target after move_base's max_moves as driven (Eye measures again)
