# nodes/dummy (youbot.launch loads it): Dummy, the table-mounted arm. Every other ~param keeps its
# default in the code (rats_youbot.ros_io.arm.read_params: member.MEMBER_DEFAULTS, arm.WATCHER_DEFAULTS,
# arm.GRIPPER_DEFAULTS under gripper/, pickup.PICKUP_DEFAULTS; rats.ros_io.member_runtime.RUNTIME_DEFAULTS).
robot: dummy                  # (name) robot namespace of the driver topics: /dummy/arm_1/...
