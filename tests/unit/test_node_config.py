"""config/<node>.yaml of every package is the node's parameter declaration (issue 13, issue 19
item 3): every launch file that starts the node loads it first, before its args override single
parameters - so the node's defaults, `rosparam get` and the launch file's overrides agree.
(What the declarations say and that no code reads past them: test_params_declared.py.)"""
import glob
import os
import xml.etree.ElementTree as ET

import pytest

SRC = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))), "src")


def declared_nodes():
    out = []
    for path in sorted(glob.glob(os.path.join(SRC, "*", "config", "*.yaml"))):
        pkg_dir = os.path.dirname(os.path.dirname(path))
        node = os.path.basename(path)[:-5]
        if os.path.exists(os.path.join(pkg_dir, "nodes", node)):
            out.append((os.path.basename(pkg_dir), node))
    return out


def launched(pkg, node):
    """(launch file, <node> element) of every launch file in the workspace that starts pkg/node."""
    out = []
    for path in sorted(glob.glob(os.path.join(SRC, "*", "launch", "*.launch"))):
        for el in ET.parse(path).getroot().iter("node"):
            if el.get("pkg") == pkg and el.get("type") == node:
                out.append((os.path.relpath(path, SRC), el))
    return out


@pytest.mark.parametrize("pkg,node", declared_nodes())
def test_every_launch_of_the_node_loads_its_declaration_first(pkg, node):
    want = "$(find %s)/config/%s.yaml" % (pkg, node)
    for where, el in launched(pkg, node):
        children = [c for c in el if c.tag in ("rosparam", "param")]
        assert children, "%s: %s starts without its parameters (%s)" % (where, node, want)
        first = children[0]
        assert first.tag == "rosparam" and first.get("command") == "load" and first.get("file") == want, \
            "%s: %s must load %s before its other parameters" % (where, node, want)


def launch_params(path):
    """The parameter names ``path`` sets, in roslaunch's order (its own loader, default args; a
    required arg gets a placeholder)."""
    import re
    import roslaunch.config
    from roslaunch.core import RLException
    args = []
    while True:
        try:
            cfg = roslaunch.config.load_config_default([(path, args)] if args else [path], None, verbose=False)
            return [p.key for p in cfg.params.values()]
        except RLException as e:
            missing = re.search(r"requires the '(\w+)' arg", str(e))
            if not missing:
                raise
            args.append("%s:=placeholder" % missing.group(1))


@pytest.mark.parametrize("path", sorted(glob.glob(os.path.join(SRC, "*", "launch", "*.launch"))),
                         ids=os.path.basename)
def test_no_launch_sets_a_parameter_inside_another(path):
    """A name the launch sets to a value and also uses as a namespace: the parameter server keeps
    only the last one set (rose's ~localization: fused once wiped the ~localization/<key>
    calibration loaded before it)."""
    keys = launch_params(path)
    names = set(keys)
    clash = sorted(k for k in names if any(o.startswith(k.rstrip("/") + "/") for o in names))
    assert not clash, "%s sets %s both as a value and as a namespace" % (os.path.relpath(path, SRC), clash)


def test_the_lab_nodes_are_declared():
    """The nodes the lab runs all have a declaration (a new node without one fails here)."""
    nodes = set(declared_nodes())
    for pkg, node in [("lab_sim", "lab_sim"), ("rats", "rats_core"), ("rats_perception", "hawk"),
                      ("rats_perception", "eye"), ("rats_lab", "lab_markers"), ("rats_lab", "tidy_up")]:
        assert (pkg, node) in nodes, (pkg, node)
