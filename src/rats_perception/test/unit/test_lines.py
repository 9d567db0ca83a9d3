"""fit_lines_2d on a simulated laser scan of the lab's corner with window recesses (no master)."""
import math

import numpy as np
import pytest

import rats_perception as rp
from rats_perception import synthetic as sy


def line_in_laser(pose, n_world, d_world):
    """A world line n·p = d expressed in Hesse form in the laser frame at pose (x, y, yaw)."""
    x, y, yaw = pose
    n = np.array(n_world, dtype=float)
    d = d_world - n @ np.array([x, y])
    c, s = math.cos(yaw), math.sin(yaw)
    nl = np.array([c * n[0] + s * n[1], -s * n[0] + c * n[1]])
    if d < 0:
        nl, d = -nl, -d
    return math.atan2(nl[1], nl[0]), d


def close(line, angle, dist, tol, angle_tol=0.01):
    da = abs((line["angle"] - angle + math.pi) % (2 * math.pi) - math.pi)
    return da < angle_tol and abs(line["distance"] - dist) < tol


@pytest.mark.parametrize("pose,seed", [((2.5, 1.5, math.pi), 1), ((2.2, 1.1, math.pi - 0.1), 2),
                                       ((2.8, 1.8, math.pi + 0.05), 3), ((1.32, 1.2, math.pi), 4)])
def test_walls_not_recess(pose, seed):
    # from (1.32, 1.2) a line tilted by 6° that bridges the 1 m wall piece and the 1 m recess
    # behind it collects more inliers in a 5 cm band than either; the fit must split it
    pts = sy.scan_2d(sy.lab_walls(), pose, sigma_rel=0.01, seed=seed)
    lines = rp.fit_lines_2d(pts, threshold=0.05, max_lines=4, min_inliers=15)
    north = line_in_laser(pose, (0.0, 1.0), 0.0)     # y = 0
    east = line_in_laser(pose, (1.0, 0.0), 0.0)      # x = 0
    recess = line_in_laser(pose, (0.0, 1.0), -0.15)  # y = -0.15
    assert len(lines) >= 3
    # the recess is a separate line (not merged into the wall, which would bias it by cm) ...
    assert any(close(l, *recess, tol=0.01, angle_tol=0.03) for l in lines)
    # ... and may even have more inliers than the wall's face (pose 3); the innermost of the
    # parallel lines is the wall
    walls = rp.innermost_lines(lines, min_inliers=30)
    assert len(walls) == 2
    assert any(close(l, *north, tol=0.005) for l in walls), (north, walls)
    assert any(close(l, *east, tol=0.005) for l in walls), (east, walls)
    assert all(l["num_inliers"] >= 15 for l in lines)
    assert lines == sorted(lines, key=lambda l: -l["num_inliers"])


def test_innermost_lines_drops_clutter_and_keeps_antiparallel():
    lines = [{"angle": 0.0, "distance": 2.0, "num_inliers": 100},
             {"angle": 0.01, "distance": 2.15, "num_inliers": 150},   # recess behind the wall
             {"angle": 0.0, "distance": 1.0, "num_inliers": 5},       # clutter in front
             {"angle": math.pi, "distance": 3.0, "num_inliers": 80}]  # the opposite wall
    kept = rp.innermost_lines(lines, min_inliers=20)
    assert [l["distance"] for l in kept] == [2.0, 3.0]


def test_noise_free_exact_and_nan_skipped():
    pose = (2.5, 1.5, math.pi)
    pts = sy.scan_2d(sy.lab_walls(), pose)
    pts[::7] = np.nan
    lines = rp.fit_lines_2d(pts, threshold=0.01, max_lines=2)
    a, d = line_in_laser(pose, (1.0, 0.0), 0.0)
    assert any(close(l, a, d, tol=1e-6) for l in lines)
    assert all(l["rms"] < 1e-6 for l in lines)


def test_nothing_to_find_is_empty():
    rng = np.random.default_rng(0)
    assert rp.fit_lines_2d(rng.uniform(-1, 1, (5, 2)), threshold=0.01, min_inliers=10) == []
    assert rp.fit_lines_2d(np.full((50, 2), np.nan), threshold=0.01) == []


@pytest.mark.parametrize("points,kw,match", [
    (np.zeros((10, 3)), {}, r"\(N, 2\)"),
    (np.zeros((0, 2)), {}, "empty"),
    (np.array([["a", "b"]]), {}, "numeric"),
    (np.zeros((10, 2)), {"threshold": 0}, "threshold"),
    (np.zeros((10, 2)), {"max_lines": 0}, "max_lines"),
])
def test_bad_input(points, kw, match):
    with pytest.raises(ValueError, match=match):
        rp.fit_lines_2d(points, **kw)


def test_nearest_parallel_line_takes_the_face_not_the_recess():
    """A tilted RANSAC line can bridge a wall face and the recess 0.15 m behind it (seen in the lab
    ~1 scan in 5 with a 5 cm band); with the normal known, the face's cluster wins."""
    import math
    import numpy as np
    import rats_perception as rp
    rng = np.random.default_rng(3)
    for trial in range(20):
        face = np.column_stack([rng.uniform(-1.3, -0.3, 300), np.full(300, 1.2)])      # wall face, y = 1.2
        recess = np.column_stack([rng.uniform(-0.3, 0.7, 250), np.full(250, 1.35)])    # niche behind it
        side = np.column_stack([np.full(40, -0.3), rng.uniform(1.2, 1.35, 40)])         # niche's side wall
        pts = np.vstack([face, recess, side])
        r = np.hypot(pts[:, 0], pts[:, 1])
        pts *= (1 + np.clip(rng.normal(0, 0.01, len(r)), -0.03, 0.03))[:, None]        # Hokuyo noise model
        line = rp.nearest_parallel_line(pts, math.pi / 2, threshold=0.03, min_inliers=30)
        assert line is not None and abs(line["distance"] - 1.2) < 0.005, (trial, line)
    assert rp.nearest_parallel_line(np.zeros((0, 2)), 0.0) is None
    assert rp.nearest_parallel_line(pts, -math.pi / 2, min_inliers=30) is None   # nothing on that side
