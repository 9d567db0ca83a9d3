import pytest

from rats_lab.markers import LIGHT_COLOURS, UNKNOWN_COLOUR, light_marker


def test_each_light_state_has_its_colour():
    for state, rgba in LIGHT_COLOURS.items():
        m = light_marker(" %s\n" % state.upper(), "dummy/arm_link_0", [0, 0, 0.7], 0.08)
        assert m["rgba"] == rgba and m["known"] and m["text"] == state
    colours = [tuple(LIGHT_COLOURS[c]) for c in ("red", "yellow", "green")]
    assert len(set(colours)) == 3, colours   # three lights, three distinct colours
    assert UNKNOWN_COLOUR not in colours


def test_unknown_or_missing_state_is_grey():
    for state in ("", None, "blue"):
        m = light_marker(state, "map", (1, 2, 3), 0.1)
        assert m["rgba"] == UNKNOWN_COLOUR and not m["known"]
    assert light_marker(None, "map", (1, 2, 3), 0.1)["position"] == (1.0, 2.0, 3.0)


def test_bad_parameters_are_refused():
    with pytest.raises(ValueError, match="position"):
        light_marker("red", "map", [0, 0], 0.1)
    with pytest.raises(ValueError, match="diameter"):
        light_marker("red", "map", [0, 0, 0], 0.0)
