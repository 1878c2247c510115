"""Task-space dynamics and orientation coordinates (task_space.hpp), against independent NumPy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control_plant import LinearPlant
from screwsim import _core
from screwsim import control as C


def Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def test_rotation_log_and_exp_are_inverse_up_to_pi():
    rng = np.random.default_rng(20)
    for angle in [0.0, 1e-9, 0.3, 2.0, math.pi - 1e-6, math.pi]:
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        R = _core.rotation_exp(angle * axis)
        np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
        v = _core.rotation_log(R)
        assert np.linalg.norm(v) == pytest.approx(angle, abs=1e-9)
        np.testing.assert_allclose(_core.rotation_exp(v), R, atol=1e-9)


def test_euler_zyx_matches_the_papers_convention():
    g, b, a = 0.3, -0.4, 2.5
    R = Rz(a) @ Ry(b) @ Rx(g)
    np.testing.assert_allclose(_core.euler_zyx_from_rotation(R), [g, b, a], atol=1e-12)


def test_euler_rate_matrix_maps_angle_rates_to_angular_velocity():
    rng = np.random.default_rng(21)
    for _ in range(10):
        phi = rng.uniform(-1.2, 1.2, 3)
        rate = rng.normal(size=3)
        h = 1e-6
        R = lambda p: Rz(p[2]) @ Ry(p[1]) @ Rx(p[0])
        Rd = (R(phi + h * rate) - R(phi - h * rate)) / (2 * h)
        W = Rd @ R(phi).T  # [omega]x in the fixed frame
        omega = np.array([W[2, 1], W[0, 2], W[1, 0]])
        S = _core.euler_zyx_rate_matrix(phi)
        np.testing.assert_allclose(S @ rate, omega, atol=1e-8)
        Sd_num = (_core.euler_zyx_rate_matrix(phi + h * rate) - _core.euler_zyx_rate_matrix(phi - h * rate)) / (2 * h)
        np.testing.assert_allclose(_core.euler_zyx_rate_matrix_dot(phi, rate), Sd_num, atol=1e-8)


def test_both_task_forms_produce_the_commanded_task_acceleration():
    rng = np.random.default_rng(22)
    A = rng.normal(size=(7, 7))
    M = A @ A.T + np.eye(7)
    J = rng.normal(size=(6, 7))
    jdqd = rng.normal(size=6)
    s = _core.make_robot_state(q=np.zeros(7), qd=np.zeros(7), M=M, bias=np.zeros(7), J_WP=J,
                               Jdot_qd_WP=jdqd, p_WP=np.zeros(3), R_WP=np.eye(3),
                               F_ext_P_W=np.zeros(6), q_min=-np.ones(7), q_max=np.ones(7),
                               tau_max=np.ones(7))
    a, W = rng.normal(size=6), rng.normal(size=6)
    Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    for form in (_core.TaskDynamicsForm.OPERATIONAL_SPACE, _core.TaskDynamicsForm.PSEUDOINVERSE):
        tau = _core.task_torque(state=s, form=form, accel=a, wrench=W)
        # xdd = J qdd + Jdot qd = J M^-1 tau + Jdot qd = a + Lambda^-1 W
        xdd = J @ np.linalg.solve(M, tau) + jdqd
        np.testing.assert_allclose(xdd, a + np.linalg.solve(Lam, W), rtol=1e-9, atol=1e-9)


def run_line(plant_seed, **phase_kw):
    plant = LinearPlant(seed=plant_seed)
    phase = C.Phase(motion=C.Motion.line(direction=(1, 1, 0), distance=0.05, speed=0.02, blend=0.2),
                    null_space=C.NullSpace(posture=False, d=0.0), duration=3.0, **phase_kw)
    return plant.run(phase.controller(), 3.0), plant


def test_pseudoinverse_and_operational_space_forms_give_the_same_task_motion():
    a, _ = run_line(23, dynamics="operational_space")
    b, _ = run_line(23, dynamics="pseudoinverse")
    np.testing.assert_allclose(a["x"], b["x"], atol=1e-10)


def test_paper_pid_tracks_a_smooth_line_on_an_exact_model():
    rec, _ = run_line(24)
    t = rec["t"]
    s = np.array([_core.time_scaling(ti, 0.05 / 0.02 + 0.2, 0.2)[0] for ti in t])
    ref = np.outer(s, np.array([1, 1, 0]) / math.sqrt(2) * 0.05)
    assert np.abs(rec["x"][:, :3] - ref).max() < 5e-6  # the 1 kHz zero-order hold


@pytest.mark.parametrize("orientation", ["rotation_vector", "euler_zyx"])
def test_rotation_about_a_fixed_axis_is_tracked_in_both_orientation_coordinates(orientation):
    plant = LinearPlant(seed=25)
    phase = C.Phase(motion=C.Motion.rotation(axis=(0, 0, 1), angle=2.5, speed=1.0, blend=0.3),
                    orientation=orientation, null_space=C.NullSpace(posture=False, d=0.0),
                    duration=3.5)
    rec = plant.run(phase.controller(), 3.5)
    assert rec["x"][-1, 5] == pytest.approx(2.5, abs=1e-5)
    assert np.abs(rec["x"][:, :5]).max() < 1e-5
    assert rec["aux"][:, 7].max() < 1e-4  # |orientation error|


def test_time_scaling_is_smooth_and_reaches_one():
    T, tb = 2.0, 0.5
    t = np.linspace(-0.1, 2.1, 2201)
    s = np.array([_core.time_scaling(ti, T, tb) for ti in t])
    assert s[0, 0] == 0 and s[-1, 0] == 1
    # velocity continuous, peak 1 / (T - tb), acceleration bounded and zero at the ends
    assert np.abs(np.diff(s[:, 1])).max() < 5e-3
    assert s[:, 1].max() == pytest.approx(1 / (T - tb))
    # numerical derivatives agree
    np.testing.assert_allclose(np.gradient(s[:, 0], t)[5:-5], s[5:-5, 1], atol=2e-3)
