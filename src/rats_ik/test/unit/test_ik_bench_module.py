"""rats_ik._bench: the benchmark's timing loops, apart from the API module rats_ik._core."""
import numpy as np
import pytest

import rats_ik
from rats_ik import _bench


def test_timing_entry_points_take_an_arms_kinematics():
    arm = rats_ik.YoubotArm()
    Ts = np.array([rats_ik.fk(rats_ik.CANDLE), rats_ik.fk(rats_ik.FOLD)])
    mean, each = _bench.time_ik(arm._k, Ts, rats_ik.CONFIGS.index(rats_ik.FRONT_ELBOW_UP), 1)
    assert mean > 0 and each.shape == (2,)
    mean, each = _bench.time_ik_all(arm._k, Ts, 1)
    assert mean > 0 and each.shape == (2,)
    q, rc, each = _bench.kdl_ik_batch(arm._k, Ts, "lma", rats_ik.CANDLE)
    assert q.shape == (2, 5) and rc.shape == (2,) and each.shape == (2,)
    assert np.abs(rats_ik.fk(q[0])[:3, 3] - Ts[0][:3, 3]).max() < 1e-4
    with pytest.raises(ValueError, match="solver"):
        _bench.kdl_ik_batch(arm._k, Ts, "newton", rats_ik.CANDLE)
    with pytest.raises(ValueError, match="poses"):
        _bench.time_ik_all(arm._k, np.zeros((2, 3, 3)), 1)


def test_the_api_module_has_no_timing_loops():
    assert not any(hasattr(rats_ik._core, n) for n in ("time_ik", "time_ik_all", "kdl_ik_batch"))
    assert not any(hasattr(rats_ik.YoubotArm()._k, n) for n in ("time_ik", "time_ik_all", "kdl_ik_batch"))
