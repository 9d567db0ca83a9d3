"""Shared helpers for the rats_ik unit tests (no ROS master needed). Import the fixtures
explicitly (from rats_ik_testutil import arm, geo_raw) — no conftest.py, so that the suites of
several packages can run in one pytest process."""
import math

import numpy as np
import pytest
import yaml

import rats_ik
from youbot_lab_description import geometry


def rot_error(R_a, R_b):
    """Angle (rad) of the rotation between two rotation matrices (batch: (..., 3, 3))."""
    R = np.einsum("...ji,...jk->...ik", R_a, R_b)
    c = (np.trace(R, axis1=-2, axis2=-1) - 1.0) / 2.0
    # acos is ill-conditioned near 0: use the skew part too
    s = np.linalg.norm(np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0],
                                 R[..., 1, 0] - R[..., 0, 1]], axis=-1), axis=-1) / 2.0
    return np.arctan2(s, c)


@pytest.fixture(scope="session")
def arm():
    return rats_ik.YoubotArm()


@pytest.fixture(scope="session")
def geo_raw():
    """THE geometry file read with plain yaml (independent of youbot_lab_description.geometry)."""
    with open(geometry.default_path()) as f:
        return yaml.safe_load(f)


def random_q(rng, n, arm):
    return rng.uniform(arm.lower, arm.upper, size=(n, 5))


__all__ = ["rot_error", "random_q", "math"]
