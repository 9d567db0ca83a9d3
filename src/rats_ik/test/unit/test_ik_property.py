"""Property test (hypothesis): for any joint vector inside the limits, some configuration of
ik(fk(q)) gives q back and every configuration that answers reproduces the pose."""
import numpy as np
from hypothesis import given, settings, strategies as st

import rats_ik

ARM = rats_ik.YoubotArm()
joint_vectors = st.tuples(*[st.floats(float(lo), float(hi), allow_nan=False)
                            for lo, hi in zip(ARM.lower, ARM.upper)])


@settings(max_examples=400, deadline=None, derandomize=True)
@given(joint_vectors)
def test_round_trip_property(q):
    q = np.array(q)
    T = ARM.fk(q)
    sols = ARM.ik_all(T, q)
    assert min(np.abs(s - q).max() for _, s in sols) < 1e-6
    for config, s in sols:
        assert ARM.within_limits(s)
        assert np.abs(ARM.fk(s) - T).max() < 1e-6, config
