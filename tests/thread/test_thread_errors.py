"""Bad input to ThreadModel and its calls raises ValueError (or TypeError) naming the argument."""

import math
import re

import numpy as np
import pytest
from screwsim import ThreadGeometry, ThreadModel, _core


@pytest.fixture(scope="module")
def model():
    return ThreadModel(ThreadGeometry.paper())


def raises(exc, message):
    return pytest.raises(exc, match="^" + re.escape(message) + "$")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"stiffness": 0.0}, "stiffness must be a finite number in (0.0, inf], got 0.0"),
        ({"stiffness": math.inf}, "stiffness must be a finite number in (0.0, inf], got inf"),
        ({"friction": -0.1}, "friction must be a finite number in [0.0, 10.0], got -0.1"),
        ({"friction": math.nan}, "friction must be a finite number in [0.0, 10.0], got nan"),
        ({"sections": 0}, "sections must be an integer in [1, 100000], got 0"),
        ({"sections": 100001}, "sections must be an integer in [1, 100000], got 100001"),
        ({"refine": 0}, "refine must be an integer in [1, 64], got 0"),
        ({"refine": 65}, "refine must be an integer in [1, 64], got 65"),
        ({"hole_depth": -1.0}, "hole_depth must be a finite number in (0.0, inf], got -1.0"),
        ({"slip_velocity": 0.0}, "slip_velocity must be a finite number in (0.0, inf], got 0.0"),
        ({"damping": -1.0}, "damping must be a finite number in [0.0, inf], got -1.0"),
    ],
)
def test_bad_settings_raise_naming_the_parameter(kwargs, message):
    with raises(ValueError, message):
        ThreadModel(ThreadGeometry.paper(), **kwargs)


def test_sections_must_be_an_integer():
    with raises(TypeError, "sections must be an integer, got float"):
        ThreadModel(ThreadGeometry.paper(), sections=20.0)
    with raises(TypeError, "refine must be an integer, got float"):
        ThreadModel(ThreadGeometry.paper(), refine=4.0)


@pytest.mark.parametrize(
    "hole, message",
    [
        ({"pitch": 1.5e-3}, "hole.pitch must equal screw.pitch=0.0013, got 0.0015"),
        (
            {"minor_radius": 3.8e-3},
            (
                "hole.minor_radius must be in (screw.minor_radius=0.0038, screw.major_radius=0.005), "
                "got 0.0038"
            ),
        ),
        (
            {"minor_radius": 5.1e-3, "major_radius": 6e-3},
            (
                "hole.minor_radius must be in (screw.minor_radius=0.0038, screw.major_radius=0.005), "
                "got 0.0051"
            ),
        ),
        (
            {"major_radius": 4.9e-3, "minor_radius": 4e-3},
            "hole.major_radius must exceed screw.major_radius=0.005, got 0.0049",
        ),
    ],
)
def test_a_hole_that_cannot_take_the_screw_is_rejected(hole, message):
    g = ThreadGeometry.paper()
    with raises(ValueError, message):
        ThreadModel(g, g.tapped_hole().replace(**hole))


def test_the_native_core_validates_too():
    g = _core.ThreadGeometry(pitch=-1.0, major_radius=5e-3, minor_radius=3.8e-3, length=0.02)
    h = _core.ThreadGeometry(pitch=1e-3, major_radius=6e-3, minor_radius=4e-3, length=0.02)
    with raises(ValueError, "screw.pitch must be a finite number > 0, got -1"):
        _core.ThreadModel(screw=g, hole=h)
    g = _core.ThreadGeometry(pitch=1e-3, major_radius=5e-3, minor_radius=3.8e-3, length=0.02)
    with raises(ValueError, "sections must be an integer in [1, 100000], got 0"):
        _core.ThreadModel(screw=g, hole=h, sections=0)
    with raises(ValueError, "refine must be an integer in [1, 64], got 0"):
        _core.ThreadModel(screw=g, hole=h, refine=0)
    with raises(ValueError, "friction must be a finite number in [0, 10], got -1"):
        _core.ThreadModel(screw=g, hole=h, friction=-1.0)


def test_pose_must_be_a_4x4_array(model):
    with raises(ValueError, "X_hs must have shape (4, 4), got (3, 3)"):
        model.wrench(np.eye(3))
    with raises(TypeError, "X_hs must be an array of numbers"):
        model.wrench("pose")


def test_pose_must_be_finite(model):
    X = np.eye(4)
    X[0, 3] = math.nan
    with raises(ValueError, "X_hs must be finite"):
        model.wrench(X)
    with raises(ValueError, "X_hs must be finite"):
        model.section(0.0, X)


def test_pose_must_be_rigid(model):
    X = np.eye(4)
    X[0, 0] = 2.0
    with raises(
        ValueError,
        "X_hs must be a rigid transform: its rotation block must be "
        "orthonormal with determinant +1, got max|R^T R - I| = 3, det(R) = 2",
    ):
        model.wrench(X)
    with raises(
        ValueError,
        "X_hs must be a rigid transform: its rotation block must be "
        "orthonormal with determinant +1, got max|R^T R - I| = 0, det(R) = -1",
    ):
        model.wrench(np.diag([1.0, 1.0, -1.0, 1.0]))
    X = np.eye(4)
    X[3, 0] = 0.1
    with raises(
        ValueError,
        "X_hs must be a homogeneous transform with last row [0, 0, 0, 1], got [0.1, 0, 0, 1]",
    ):
        model.wrench(X)


def test_twist_must_be_a_finite_6_vector(model):
    with raises(ValueError, "V_hs must have shape (6,), got (5,)"):
        model.wrench(np.eye(4), np.zeros(5))
    with raises(ValueError, "V_hs must be finite"):
        model.wrench(np.eye(4), [0, 0, 0, math.inf, 0, 0])


def test_batch_shapes_and_rigidity_are_checked_per_pose(model):
    with raises(ValueError, "X_hs must have shape (n, 4, 4), got (4, 4)"):
        model.wrench_batch(np.eye(4))
    Xs = np.repeat(np.eye(4)[None], 3, axis=0)
    with raises(ValueError, "V_hs must have shape (3, 6) to match X_hs, got (2, 6)"):
        model.wrench_batch(Xs, np.zeros((2, 6)))
    with raises(ValueError, "V_hs must have shape (n, 6), got (3,)"):
        model.wrench_batch(Xs, np.zeros(3))
    Xs[1, 0, 0] = 3.0
    with raises(
        ValueError,
        "X_hs[1] must be a rigid transform: its rotation block must be "
        "orthonormal with determinant +1, got max|R^T R - I| = 8, det(R) = 3",
    ):
        model.wrench_batch(Xs)


def test_section_angle_must_be_finite(model):
    with raises(ValueError, "phi must be a finite number in [-inf, inf], got nan"):
        model.section(math.nan, np.eye(4))


def test_axial_stiffness_arguments_are_checked(model):
    with raises(ValueError, "loads must be finite numbers > 0, got [-1.0]"):
        model.axial_stiffness([-1.0])
    with raises(ValueError, "direction must be +1 or -1, got 0"):
        model.axial_stiffness([1.0], direction=0)
