# nodes/dummy: Dummy, the table-mounted arm. It has no ~params of its own: every one is declared in
# what the arm members share (arm_member.yaml, arm.yaml, pickup.yaml; rats' member_runtime.yaml);
# this file sets Dummy's values of them. youbot.launch loads it, then its args.
robot: dummy                  # (name) robot namespace of the driver topics: /dummy/arm_1/...
