"""~params of the arm members (rats_youbot.ros_io.read_params) with a fake rospy (no master)."""
from rats_youbot import arm as A
from rats_youbot.member import MEMBER_DEFAULTS
from rats_youbot.ros_io import TOPIC_DEFAULTS, _resolve, read_params


class FakeRospy:
    def __init__(self, params):
        self.params = params

    def get_param(self, name, default=None):
        return self.params.get(name, default)


def test_defaults_are_the_driver_topics_in_the_member_namespace():
    robot, cfg, wcfg, gcfg, topics = read_params(FakeRospy({}), "rose", MEMBER_DEFAULTS)
    assert robot == "rose"
    assert cfg == MEMBER_DEFAULTS and wcfg == A.WATCHER_DEFAULTS and gcfg == A.GRIPPER_DEFAULTS
    assert topics["local_frame"] == "rose/arm_link_0"
    assert _resolve(robot, topics["arm_command_topic"]) == "/rose/arm_1/arm_controller/position_command"
    assert _resolve(robot, topics["gripper_command_topic"]) == "/rose/arm_1/gripper_controller/position_command"
    assert _resolve(robot, topics["joint_states_topic"]) == "/rose/arm_1/joint_states"
    assert set(TOPIC_DEFAULTS) < set(topics)


def test_overrides():
    robot, cfg, wcfg, gcfg, topics = read_params(FakeRospy({
        "~robot": "/youbot2", "~joint_states_topic": "/joint_states", "~tolerance": 0.02, "~max_resends": 3.0,
        "~settle_time": 0.5, "~gripper/timeout": 9, "~lock_timeout": 0}), "dummy", MEMBER_DEFAULTS)
    assert robot == "youbot2" and topics["local_frame"] == "youbot2/arm_link_0"
    assert _resolve(robot, topics["joint_states_topic"]) == "/joint_states"      # absolute stays
    assert wcfg["tolerance"] == 0.02 and wcfg["max_resends"] == 3 and isinstance(wcfg["max_resends"], int)
    assert wcfg["settle_time"] == 0.5 and gcfg["timeout"] == 9.0 and cfg["lock_timeout"] == 0.0
