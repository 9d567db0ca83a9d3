"""~params of the arm members, Rose's base and the light (rats_youbot.ros_io) with a fake rospy (no master)."""
import os

import yaml

from rats_youbot import arm as A
from rats_youbot import localization as L
from rats_youbot.member import MEMBER_DEFAULTS
from rats_youbot.ros_io.arm import ARM_IO_DEFAULTS, SHARED_PARAMS, read_params
from rats_youbot.ros_io.base import BASE_IO_DEFAULTS, read_base_params
from rats_youbot.ros_io.clock import resolve
from rats_youbot.ros_io.light import read_light_params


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
    assert resolve(robot, topics["arm_command_topic"]) == "/rose/arm_1/arm_controller/position_command"
    assert resolve(robot, topics["gripper_command_topic"]) == "/rose/arm_1/gripper_controller/position_command"
    assert resolve(robot, topics["joint_states_topic"]) == "/rose/arm_1/joint_states"
    assert set(topics) == set(ARM_IO_DEFAULTS) - {"robot"}   # RosArmIO's keyword arguments


def test_overrides():
    robot, cfg, wcfg, gcfg, topics = read_params(FakeRospy({
        "~robot": "/youbot2", "~joint_states_topic": "/joint_states", "~tolerance": 0.02, "~max_resends": 3.0,
        "~settle_time": 0.5, "~gripper/timeout": 9, "~lock_timeout": 0}), "dummy", MEMBER_DEFAULTS)
    assert robot == "youbot2" and topics["local_frame"] == "youbot2/arm_link_0"
    assert resolve(robot, topics["joint_states_topic"]) == "/joint_states"      # absolute stays
    assert wcfg["tolerance"] == 0.02 and wcfg["max_resends"] == 3 and isinstance(wcfg["max_resends"], int)
    assert wcfg["settle_time"] == 0.5 and gcfg["timeout"] == 9.0 and cfg["lock_timeout"] == 0.0


def test_base_params_derive_their_frames_from_the_robot():
    p = read_base_params(FakeRospy({"~localizer": "thesis", "~map_frame": "world"}), "rose")
    assert p["io"]["odom_frame"] == "rose/odom" and p["io"]["base_frame"] == "rose/base_footprint"
    assert p["io"]["map_frame"] == "world" and p["localizer"].source == "thesis"
    assert p["map_file"].endswith("lab_map.yaml") and p["io"]["tf_rate"] == 20.0


def test_light_topics_are_a_list_or_one_string():
    cfg, sources = read_light_params(FakeRospy({"~joint_states_topics": "/a/js, /b/js", "~odom_topics": []}))
    assert sources == [("/a/js", "joint_states"), ("/b/js", "joint_states")] and cfg["blink_time"] == 5.0


CONFIG = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "config")


def private_params(*names):
    """{"~name": value} of config files as youbot.launch loads them into a node, in order (later wins)."""
    out = {}

    def put(prefix, d):
        for k, v in d.items():
            if isinstance(v, dict) and v:
                put(prefix + k + "/", v)
            else:
                out[prefix + k] = v
    for name in names:
        with open(os.path.join(CONFIG, name)) as f:
            put("~", yaml.safe_load(f) or {})
    return out


def test_roses_calibration_overrides_the_declared_localization_defaults():
    with open(os.path.join(CONFIG, "rose_calibration.yaml")) as f:
        cal = yaml.safe_load(f)["localization"]
    p = read_base_params(FakeRospy(private_params("rose.yaml", "rose_calibration.yaml")), "rose")
    cfg = p["localizer"].cfg
    assert {k: cfg[k] for k in cal} == cal
    assert {k: v for k, v in cfg.items() if k not in cal} == {k: v for k, v in L.LOCALIZATION_DEFAULTS.items()
                                                               if k not in cal}


def test_the_arm_nodes_files_set_only_declared_parameters():
    """dummy.yaml has no parameter of its own; rose.yaml's own are her base's and ~drive_<key> (a
    misspelt shared name would become one of them)."""
    assert set(private_params("dummy.yaml")) <= {"~" + k for k in SHARED_PARAMS}
    assert set(BASE_IO_DEFAULTS) == {"map_file", "map", "localizer", "initial_pose", "laser_offset", "map_frame",
                                     "odom_frame", "base_frame", "tf_rate", "pose_rate", "transform_tolerance",
                                     "cmd_vel_topic", "odom_topic", "scan_topic"}
