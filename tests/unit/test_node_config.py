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


def test_the_lab_nodes_are_declared():
    """The nodes the lab runs all have a declaration (a new node without one fails here)."""
    nodes = set(declared_nodes())
    for pkg, node in [("lab_sim", "lab_sim"), ("rats", "rats_core"), ("rats_perception", "hawk"),
                      ("rats_perception", "eye"), ("rats_lab", "lab_markers"), ("rats_lab", "tidy_up")]:
        assert (pkg, node) in nodes, (pkg, node)
