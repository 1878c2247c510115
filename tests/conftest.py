"""Shared fixtures: the default scene, a posture with the tool above the screw head, and the
thread wrench kernel for a test."""

from __future__ import annotations

import math

import numpy as np
import pytest

import screwsim
from screwsim.kinematics import solve_ik, tool_down
from screwsim.sim import Simulation


@pytest.fixture(scope="session")
def default_scene_config():
    return screwsim.SceneConfig()


@pytest.fixture
def sim():
    """A fresh simulation of the default scene."""
    return Simulation(screwsim.build_scene())


@pytest.fixture(scope="session")
def above_head_posture():
    """Joint angles with the tip 20 mm above the head centre, tilted by pi/10."""
    scene = screwsim.build_scene()
    p = np.array(scene.config.head_position) + [0.0, 0.0, 0.02]
    return solve_ik(scene.model, p, tool_down(tilt=math.pi / 10))


@pytest.fixture
def thread_kernel(request):
    """The wrench kernel ``request.param`` (screwsim.set_thread_kernel) for the test, then the
    one before; parametrize it with ``indirect=True``."""
    before = screwsim.thread_kernel()
    screwsim.set_thread_kernel(request.param)
    yield request.param
    screwsim.set_thread_kernel(before)
