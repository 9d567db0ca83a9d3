"""Shared helpers for the lab_sim unit tests (no ROS master needed). Import the fixture
explicitly (from lab_sim_testutil import world) - no conftest.py, so that the suites of several
packages can run in one pytest process."""
import math

import numpy as np
import pytest

from lab_sim.arm import FINGERS
from lab_sim.world import World

GRASP_Z = 0.003   # tool point (fingertip ends) 3 mm above the floor: fingers cover 9 of the 12 mm


@pytest.fixture
def world():
    w = World(seed=1, noise=False)
    yield w
    w.close()


def arm_q(w, robot):
    return np.array(w.arms[robot].joint_positions()[0])


def move(w, robot, q, seconds):
    w.arms[robot].command_positions(q)
    w.step(int(round(seconds / w.dt)))


def move_until_reached(w, robot, q, max_seconds, tol=1e-3, chunk=0.25):
    """Command ``q`` (the arm joints in order) and step until every joint is within ``tol`` rad of
    it or ``max_seconds`` of sim time passed; returns the last reading (arm joints, then fingers)."""
    arm = w.arms[robot]
    arm.command_positions(dict(zip(arm.names, q)))
    for _ in range(int(math.ceil(max_seconds / chunk))):
        w.step(int(round(chunk / w.dt)))
        reading = arm_q(w, robot)
        if np.abs(reading[:5] - q).max() < tol:
            break
    return reading


def grip(w, robot, value, seconds=1.0):
    w.arms[robot].command_positions({f: value for f in FINGERS})
    w.step(int(round(seconds / w.dt)))

