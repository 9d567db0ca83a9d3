"""A node's parameters, declared once, and the one typed ``~param`` loader (ROS-free: the
parameter getter is injected; :func:`ros_helpers.ros_io.load_params` passes rospy's).

    from ros_helpers import params
    DEFAULTS = params.declared("rats_perception", "hawk")   # config/hawk.yaml: name -> default
    cfg = params.load_params(DEFAULTS, "~", rospy.get_param) # ~<key> for every key, typed as its default

**The declaration** is the node's ``config/<node>.yaml`` in its package: every parameter the node
reads, its default as the value and its unit (or, in brackets, what it names) in the line's
comment::

    cloud_timeout: 10.0    # s (wall) to wait for each fresh cloud
    map_frame: map         # (frame) positions are written in this frame
    base:                  # a block mapping is a namespace: ~base/v_max
      v_max: 0.25          # m/s per axis

A flow mapping on one line (``color: {hsv_min: [...], ...}  # (hsv) ...``) is one dict-valued
parameter. The launch file loads the same file (so ``rosparam get`` shows every value) and then
sets what its args override; the code takes its defaults from the file, so a default lives in one
place.

A value takes its default's type: a bool stays a bool (``"false"``/``0`` are False), an int or float
is converted, a list of numbers stays a list of floats, a string is a string; ``None`` and dict
defaults take the value as given. A value that cannot take that type raises ValueError naming the
parameter, so a node with a bad parameter fails at start with a clear message, not later.
"""
import functools
import numbers
import os
import re

import yaml

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def typed(name, value, default):
    """``value`` converted to the type of ``default`` (see the module doc); ValueError names ``name``."""
    if default is None or isinstance(default, dict):
        return value
    try:
        if isinstance(default, bool):
            if isinstance(value, bool):
                return value
            text = str(value).strip().lower()
            if text in _TRUE or text in _FALSE:
                return text in _TRUE
            raise ValueError("not a bool")
        if isinstance(default, (list, tuple)):
            if isinstance(value, str) or not hasattr(value, "__iter__"):
                raise ValueError("not a list")
            items = list(value)
            if default and all(isinstance(d, numbers.Real) and not isinstance(d, bool) for d in default):
                return [float(v) for v in items]
            return items
        if isinstance(default, numbers.Integral):
            if isinstance(value, float) and not value.is_integer():
                raise ValueError("not a whole number")
            return int(value)
        if isinstance(default, numbers.Real):
            if isinstance(value, bool):
                raise ValueError("a bool, not a number")
            return float(value)
        return type(default)(value)
    except (TypeError, ValueError) as e:
        raise ValueError("parameter %s: %r is not a %s like its default %r (%s)"
                         % (name, value, type(default).__name__, default, e))


def load_params(defaults, prefix, get_param):
    """``defaults`` with each key overridden by ``get_param(<prefix><key>, default)``, typed as its
    default (:func:`ros_helpers.ros_io.load_params` passes ``rospy.get_param``)."""
    return {k: typed(prefix + k, get_param(prefix + k, v), v) for k, v in defaults.items()}


# a unit ("s", "m", "m/s", "Hz", "rad", "deg", "kg", "N", "%") or, in brackets, what the value names
UNIT = re.compile(r"^\s*(\(|s\b|ms\b|m\b|m/s|m/s\^?2|rad|deg|Hz|kg|N\b|%)")


def read_declarations(text, source="<declaration>"):
    """{name: (default, unit comment)} of a declaration file's text (see the module doc); a nested
    block mapping's keys are ``ns/key``. ValueError names a parameter without a unit comment or a
    file that is not a mapping."""
    root = yaml.compose(text)
    if root is None:
        return {}
    if not isinstance(root, yaml.MappingNode):
        raise ValueError("%s: a declaration file is a mapping of parameters, got %s" % (source, root.tag))
    lines = text.splitlines()
    out = {}

    def walk(node, prefix):
        for key_node, value_node in node.value:
            name = prefix + key_node.value
            if isinstance(value_node, yaml.MappingNode) and not value_node.flow_style:
                walk(value_node, name + "/")
                continue
            line = lines[key_node.start_mark.line]
            comment = line.split("#", 1)[1] if "#" in line else ""
            if not UNIT.match(comment):
                raise ValueError("%s:%d: parameter %s has no unit comment ('# s ...', '# (frame) ...')"
                                 % (source, key_node.start_mark.line + 1, name))
            out[name] = (yaml.safe_load(yaml.serialize(value_node)), comment.strip())

    walk(root, "")
    return out


def declaration_file(package, node):
    """``config/<node>.yaml`` in ``package``'s share directory (source, devel or install space),
    found through rospkg (ROS_PACKAGE_PATH)."""
    import rospkg
    return os.path.join(rospkg.RosPack().get_path(package), "config", node + ".yaml")


@functools.lru_cache(maxsize=None)
def _declared(path):
    with open(path) as f:
        return read_declarations(f.read(), path)


def declared(package, node, namespace=""):
    """{name: default} that ``package``'s ``config/<node>.yaml`` declares (a fresh dict each call);
    with ``namespace`` ("base/"), that namespace's parameters without the prefix."""
    decl = _declared(declaration_file(package, node))
    return {k[len(namespace):]: v[0] for k, v in decl.items() if k.startswith(namespace)
            and (namespace or "/" not in k)}
