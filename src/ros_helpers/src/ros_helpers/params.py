"""One typed ``~param`` loader for every node (ROS-free: the parameter getter is injected).

    from ros_helpers.params import load_params
    cfg = load_params(DEFAULTS)                       # ~<key> for every key, typed as its default
    gcfg = load_params(GRIPPER_DEFAULTS, "~gripper/")

A value takes its default's type: a bool stays a bool (``"false"``/``0`` are False), an int or float
is converted, a list of numbers stays a list of floats, a string is a string; ``None`` and dict
defaults take the value as given. A value that cannot take that type raises ValueError naming the
parameter, so a node with a bad parameter fails at start with a clear message, not later.
"""
import numbers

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
