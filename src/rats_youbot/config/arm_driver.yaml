# Where every arm member (nodes/dummy, nodes/rose) finds its driver: every ~param of its ROS side,
# default and unit (the declaration: rats_youbot.ros_io.arm.ARM_IO_DEFAULTS is read from this file).
# Shared by both arm nodes like rats' member_runtime.yaml; a node's own config/<node>.yaml (loaded by
# youbot.launch) sets what differs (robot). Topic names are relative to the robot namespace /<robot>/.
robot: ""                     # (name) robot namespace of the driver topics; "" = the member id
local_frame: ""               # (frame) the arm's "local" frame of move_to_pose; "" = <robot>/arm_link_0
arm_command_topic: arm_1/arm_controller/position_command          # (topic) brics_actuator/JointPositions
gripper_command_topic: arm_1/gripper_controller/position_command  # (topic) brics_actuator/JointPositions
joint_states_topic: arm_1/joint_states                            # (topic) sensor_msgs/JointState
