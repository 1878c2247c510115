"""Null-space joint-limit avoidance, III-C: no task acceleration with the dynamically consistent
projector; the paper's J^+ projector leaks (measured)."""

from __future__ import annotations

import mujoco
import numpy as np
import screwsim
from screwsim import _core
from screwsim.kinematics import NOMINAL_POSTURE, arm_indices


def random_state(rng):
    A = rng.normal(size=(7, 7))
    M = A @ A.T + np.diag(rng.uniform(0.1, 2.0, 7))
    J = rng.normal(size=(6, 7))
    q = rng.uniform(-2.5, 2.5, 7)
    qd = rng.normal(size=7)
    return _core.make_robot_state(q=q, qd=qd, M=M, bias=np.zeros(7), J_WP=J,
                                  Jdot_qd_WP=np.zeros(6), p_WP=np.zeros(3), R_WP=np.eye(3),
                                  F_ext_P_W=np.zeros(6), q_min=np.full(7, -2.9),
                                  q_max=np.full(7, 3.0), tau_max=np.full(7, 100.0))


def ns(projector, posture=True, k=10.0, d=2.0):
    p = _core.NullSpaceParams()
    p.posture, p.k, p.d, p.projector = posture, k, d, projector
    return p


def task_accel(s, tau):
    return s.J_WP @ np.linalg.solve(s.M, tau)


def test_dynamically_consistent_null_space_torque_causes_no_task_acceleration():
    rng = np.random.default_rng(10)
    for _ in range(50):
        s = random_state(rng)
        tau = _core.null_space_torque(state=s, params=ns(_core.NullSpaceProjector.DYNAMICALLY_CONSISTENT))
        assert np.linalg.norm(tau) > 0.1
        leak = np.linalg.norm(task_accel(s, tau)) / np.linalg.norm(np.linalg.solve(s.M, tau))
        assert leak < 1e-10


def test_paper_pseudoinverse_projector_leaks_into_the_task():
    rng = np.random.default_rng(11)
    leaks = []
    for _ in range(50):
        s = random_state(rng)
        tau = _core.null_space_torque(state=s, params=ns(_core.NullSpaceProjector.PSEUDOINVERSE))
        # the projection itself is right: J^+ J tau_null = 0 (tau_null in the kernel of J)
        assert np.linalg.norm(s.J_WP @ tau) < 1e-9 * np.linalg.norm(tau)
        leaks.append(np.linalg.norm(task_accel(s, tau)) / np.linalg.norm(np.linalg.solve(s.M, tau)))
    assert np.median(leaks) > 0.1  # but it accelerates the task unless M is a multiple of I


def test_null_space_torque_is_the_projected_joint_limit_gradient():
    rng = np.random.default_rng(12)
    s = random_state(rng)
    q_mid = 0.5 * (s.q_min + s.q_max)
    tau0 = -2 * 10.0 * (s.q - q_mid) - 2.0 * s.qd
    J, M = s.J_WP, s.M
    P_pinv = np.eye(7) - np.linalg.pinv(J) @ J
    Lam = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    P_dc = np.eye(7) - J.T @ Lam @ J @ np.linalg.inv(M)
    got = _core.null_space_torque(state=s, params=ns(_core.NullSpaceProjector.PSEUDOINVERSE))
    np.testing.assert_allclose(got, P_pinv @ tau0, rtol=1e-9, atol=1e-9)
    got = _core.null_space_torque(state=s, params=ns(_core.NullSpaceProjector.DYNAMICALLY_CONSISTENT))
    np.testing.assert_allclose(got, P_dc @ tau0, rtol=1e-8, atol=1e-8)
    # posture off: damping only
    got = _core.null_space_torque(state=s, params=ns(_core.NullSpaceProjector.PSEUDOINVERSE,
                                                     posture=False))
    np.testing.assert_allclose(got, P_pinv @ (-2.0 * s.qd), rtol=1e-9, atol=1e-9)


def test_pseudoinverse_projector_leak_on_the_iiwa_is_measured():
    """The leak on the real arm: task acceleration per N m of posture torque (CONTROL.md)."""
    scene = screwsim.build_scene()
    m, d = scene.model, scene.data
    qadr, _ = arm_indices(m)
    adapter = _core.MujocoAdapter(m)
    rng = np.random.default_rng(13)
    lin, ang = [], []
    for _ in range(20):
        d.qpos[qadr] = NOMINAL_POSTURE + rng.uniform(-0.5, 0.5, 7)
        d.qvel[:] = 0
        mujoco.mj_forward(m, d)
        s = adapter.read(m, d)
        for proj, out in ((_core.NullSpaceProjector.PSEUDOINVERSE, True),
                          (_core.NullSpaceProjector.DYNAMICALLY_CONSISTENT, False)):
            tau = _core.null_space_torque(state=s, params=ns(proj))
            a = task_accel(s, tau) / np.linalg.norm(tau)
            if out:
                lin.append(np.linalg.norm(a[:3]))
                ang.append(np.linalg.norm(a[3:]))
            else:
                assert np.linalg.norm(a) < 1e-9
    # measured: m/s^2 and rad/s^2 of the tool per N m of null-space torque
    assert np.median(lin) > 1e-3 and np.median(ang) > 1e-2
    print(f"J+ projector leak on the iiwa: median {np.median(lin):.3g} m/s^2 and "
          f"{np.median(ang):.3g} rad/s^2 per N m (max {np.max(lin):.3g}, {np.max(ang):.3g})")
