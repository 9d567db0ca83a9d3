"""config/<node>.yaml of every package: the per-node parameters its launch file loads - each one a
parameter its node reads, of its default's type, documented with its unit (or what it names) on
its line, and the file loaded by the package's launch file (issue 13)."""
import os
import re

import pytest
import yaml

from lab_sim.bridge import PARAM_DEFAULTS as LAB_SIM_DEFAULTS
from rats.core_node import CORE_DEFAULTS
from rats.member_runtime import RUNTIME_DEFAULTS
from ros_helpers.params import typed
from rats_lab.markers import MARKER_DEFAULTS
from rats_lab.ros_io import CALIBRATE_HAWK_DEFAULTS, CALIBRATE_ROSE_DEFAULTS, TIDY_UP_DEFAULTS
from rats_perception.eye import DEFAULTS as EYE_DEFAULTS
from rats_perception.hawk import DEFAULTS as HAWK_DEFAULTS
from rats_youbot import arm as A
from rats_youbot import base as B
from rats_youbot import localization as L
from rats_youbot.base_guard import GUARD_DEFAULTS
from rats_youbot.member import MEMBER_DEFAULTS
from rats_youbot.pickup import PICKUP_DEFAULTS
from rats_youbot.ros_io import BASE_TOPIC_DEFAULTS, TOPIC_DEFAULTS
from rats_youbot.rose import DRIVE_PARAMS

SRC = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "src")
ARM = dict(RUNTIME_DEFAULTS, **MEMBER_DEFAULTS, **A.WATCHER_DEFAULTS, **PICKUP_DEFAULTS, **TOPIC_DEFAULTS,
           robot="", local_frame="")
# (package, node): (what nodes/<node> reads - the defaults it types them by, the launch file that loads it)
NODES = {
    ("rats_youbot", "dummy"): (ARM, "youbot.launch"),
    ("rats_youbot", "rose"): (dict(ARM, **BASE_TOPIC_DEFAULTS, map_file="", localization="fused", map_frame="",
                                   odom_frame="", base_frame="", tf_rate=20.0, pose_rate=10.0,
                                   transform_tolerance=0.1,
                                   **{"base/" + k: v for k, v in B.BASE_DEFAULTS.items()},
                                   **{"localization/" + k: v for k, v in L.LOCALIZATION_DEFAULTS.items()},
                                   **{"drive_" + k: v for k, v in DRIVE_PARAMS.items()}),
                              "youbot.launch"),
    ("rats_youbot", "base_guard"): (dict(GUARD_DEFAULTS, robot="", cmd_vel_topic="", odom_topic=""),
                                    "youbot.launch"),
    ("rats_perception", "hawk"): (dict(RUNTIME_DEFAULTS, **HAWK_DEFAULTS), "perception.launch"),
    ("rats_perception", "eye"): (dict(RUNTIME_DEFAULTS, **EYE_DEFAULTS), "perception.launch"),
    ("rats", "rats_core"): (CORE_DEFAULTS, "core.launch"),
    ("lab_sim", "lab_sim"): (LAB_SIM_DEFAULTS, "sim.launch"),
    ("rats_lab", "lab_markers"): (MARKER_DEFAULTS, "lab.launch"),
    ("rats_lab", "tidy_up"): (TIDY_UP_DEFAULTS, None),
    ("rats_lab", "calibrate_hawk"): (CALIBRATE_HAWK_DEFAULTS, None),
    ("rats_lab", "calibrate_rose"): (CALIBRATE_ROSE_DEFAULTS, None),
}
UNIT = re.compile(r"#\s*(\(|s\b|m\b|rad|deg|Hz|m/s)")


@pytest.mark.parametrize("pkg,node", sorted(NODES))
def test_node_config_is_known_typed_documented_and_loaded(pkg, node):
    path = os.path.join(SRC, pkg, "config", node + ".yaml")
    with open(path) as f:
        text = f.read()
    cfg = yaml.safe_load(text)
    assert isinstance(cfg, dict) and cfg, path
    known, launch_file = NODES[(pkg, node)]
    for key, value in cfg.items():
        assert key in known, "%s: %s is no parameter of nodes/%s" % (path, key, node)
        typed("~" + key, value, known[key])           # raises if the node would refuse it
        line = next(ln for ln in text.splitlines() if ln.startswith(key + ":"))
        assert UNIT.search(line), "%s: %s has no unit comment ('# s ...', '# (frame) ...')" % (path, key)
    if launch_file is None:   # a node started with rosrun (tools set its ~params on the command line)
        return
    with open(os.path.join(SRC, pkg, "launch", launch_file)) as f:
        launch = f.read()
    assert '<rosparam command="load" file="$(find %s)/config/%s.yaml"/>' % (pkg, node) in launch


def test_every_node_config_is_checked():
    """A config file named after a node of its package is in NODES (lab files, maps and calibrations
    are not node configs)."""
    for pkg in os.listdir(SRC):
        nodes_dir, config_dir = os.path.join(SRC, pkg, "nodes"), os.path.join(SRC, pkg, "config")
        if not (os.path.isdir(nodes_dir) and os.path.isdir(config_dir)):
            continue
        for node in os.listdir(nodes_dir):
            if os.path.exists(os.path.join(config_dir, node + ".yaml")):
                assert (pkg, node) in NODES, "%s/config/%s.yaml is not checked here" % (pkg, node)
