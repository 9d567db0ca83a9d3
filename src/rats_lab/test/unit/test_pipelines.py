"""The thesis pipeline's drive and the simulator agree: lab_sim's slip model was calibrated
against the thesis' table 4 at the speeds the thesis pipeline drives (thesis 6.5's case
distinction; rats_youbot.base BASE_DEFAULTS thesis_speed_upto / thesis_speeds)."""
import pytest

from lab_sim import base as sim_base
from rats_youbot import base as B


@pytest.mark.parametrize("d", [0.0, 0.004, 0.1, 0.1001, 0.3, 0.5, 0.5001, 1.2, 3.0])
def test_thesis_speeds_are_the_ones_lab_sim_was_calibrated_at(d):
    want = sim_base.thesis_speed(d) if d > 0 else 0.0
    assert B.thesis_axis_speed(d, B.BASE_DEFAULTS) == pytest.approx(want)
