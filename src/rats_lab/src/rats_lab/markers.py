"""RViz markers for the lab view (ROS-free): the signal light's state as a coloured sphere.

The light publishes its state as a string on ``/signal_light/state`` (green | yellow | red); RViz
has no display for a string, so :func:`light_marker` turns it into the fields of a
``visualization_msgs/Marker`` sphere, and ``rats_lab.ros_io.run_light_marker`` (the
``lab_markers`` node) publishes it.
"""
from ros_helpers import params

LIGHT_COLOURS = {  # RGBA, 0..1
    "green": (0.0, 0.9, 0.0, 1.0),
    "yellow": (1.0, 0.85, 0.0, 1.0),
    "red": (1.0, 0.0, 0.0, 1.0),
}
UNKNOWN_COLOUR = (0.5, 0.5, 0.5, 0.6)  # no state yet, or a state the light does not define

# the lab_markers node's private parameters (config/lab_markers.yaml)
MARKER_DEFAULTS = params.declared("rats_lab", "lab_markers")   # config/lab_markers.yaml: every ~param, its unit


def light_marker(state, frame, position, diameter):
    """dict of Marker fields for the light in ``state`` at ``position`` [m] in ``frame``.

    ``known`` is False for a state that is not green, yellow or red (shown grey)."""
    key = (state or "").strip().lower()
    if len(position) != 3:
        raise ValueError("position must be [x, y, z] in metres, got %r" % (position,))
    if not diameter > 0:
        raise ValueError("diameter must be > 0 m, got %r" % (diameter,))
    return {
        "frame_id": frame,
        "position": tuple(float(v) for v in position),
        "scale": (float(diameter),) * 3,
        "rgba": LIGHT_COLOURS.get(key, UNKNOWN_COLOUR),
        "text": key or "unknown",
        "known": key in LIGHT_COLOURS,
    }
