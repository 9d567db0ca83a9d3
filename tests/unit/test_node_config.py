"""config/<node>.yaml: the per-node parameters youbot.launch loads - each one a parameter its node
reads, of its default's type, documented with its unit (or what it names) on its line."""
import os
import re

import pytest
import yaml

from rats.member_runtime import RUNTIME_DEFAULTS
from rats.params import typed
from rats_youbot import arm as A
from rats_youbot import base as B
from rats_youbot import localization as L
from rats_youbot.base_guard import GUARD_DEFAULTS
from rats_youbot.member import MEMBER_DEFAULTS
from rats_youbot.pickup import PICKUP_DEFAULTS
from rats_youbot.ros_io import BASE_TOPIC_DEFAULTS, TOPIC_DEFAULTS

PKG = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
ARM = dict(RUNTIME_DEFAULTS, **MEMBER_DEFAULTS, **A.WATCHER_DEFAULTS, **PICKUP_DEFAULTS, **TOPIC_DEFAULTS,
           robot="", local_frame="")
# what nodes/<node> reads (the defaults it types them by)
NODES = {
    "dummy": ARM,
    "rose": dict(ARM, **BASE_TOPIC_DEFAULTS, map_file="", localization="fused", map_frame="", odom_frame="",
                 base_frame="", tf_rate=20.0, pose_rate=10.0, transform_tolerance=0.1,
                 **{"base/" + k: v for k, v in B.BASE_DEFAULTS.items()},
                 **{"localization/" + k: v for k, v in L.LOCALIZATION_DEFAULTS.items()}),
    "base_guard": dict(GUARD_DEFAULTS, robot="", cmd_vel_topic="", odom_topic=""),
}
UNIT = re.compile(r"#\s*(\(|s\b|m\b|rad|Hz|m/s)")


@pytest.mark.parametrize("node", sorted(NODES))
def test_node_config_is_known_typed_documented_and_loaded(node):
    path = os.path.join(PKG, "config", node + ".yaml")
    with open(path) as f:
        text = f.read()
    cfg = yaml.safe_load(text)
    assert isinstance(cfg, dict) and cfg, path
    known = NODES[node]
    for key, value in cfg.items():
        assert key in known, "%s: %s is no parameter of nodes/%s" % (path, key, node)
        typed("~" + key, value, known[key])           # raises if the node would refuse it
        line = next(ln for ln in text.splitlines() if ln.startswith(key + ":"))
        assert UNIT.search(line), "%s: %s has no unit comment ('# s ...', '# (frame) ...')" % (path, key)
    with open(os.path.join(PKG, "launch", "youbot.launch")) as f:
        launch = f.read()
    assert '$(find rats_youbot)/config/%s.yaml' % node in launch
