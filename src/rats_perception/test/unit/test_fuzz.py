"""Property tests: arbitrary clouds and parameters never crash the core — a result or a ValueError."""
import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

import rats_perception as rp

floats = st.floats(allow_nan=True, allow_infinity=True, width=32)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float32, st.tuples(st.integers(1, 400), st.just(6)), elements=floats),
       st.floats(0, 360), st.floats(0, 360), st.floats(0.001, 0.1), st.integers(1, 50))
def test_detect_objects_total(cloud, h0, h1, tol, min_pts):
    dets = rp.detect_objects(cloud, [h0, 0.0, 0.0], [h1, 1.0, 1.0], cluster_tolerance=tol, min_points=min_pts)
    assert isinstance(dets, list)
    for d in dets:
        assert d["num_points"] >= min_pts
        assert d["rotation"].shape == (3, 3) and d["center"].shape == (3,)


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(1, 300), st.just(2)), elements=st.floats(-1e6, 1e6) | st.just(np.nan)),
       st.floats(0.001, 1.0), st.integers(1, 6))
def test_fit_lines_total(points, threshold, max_lines):
    lines = rp.fit_lines_2d(points, threshold=threshold, max_lines=max_lines)
    assert len(lines) <= max_lines
    for l in lines:
        assert l["distance"] >= 0 and np.isfinite(l["angle"]) and l["num_inliers"] >= 2
