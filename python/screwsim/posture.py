"""Arm postures: inverse kinematics for a tool pose, used to set up phases and trials.

Set-up only (not in the control loop): damped least squares on MuJoCo's site Jacobian,
with a secondary task pulling towards a nominal posture, joint limits respected.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from . import _validate as v

# A comfortable elbow-up posture with the tool pointing down in front of the robot.
NOMINAL_POSTURE = np.array([0.0, 0.55, 0.0, -1.45, 0.0, 1.15, 0.0])


def tool_down_rotation(*, yaw: float = 0.0, tilt: float = 0.0) -> np.ndarray:
    """R_WT of a tool pointing down (tool z = world -z), turned by ``yaw`` about world z and
    tilted by ``tilt`` about the tool's own y axis so that its +x blade corner is the lowest
    point (paper II-A: tilt eta about the body y axis).

    At ``yaw = 0`` the tool's x axis (the blade's width) points along world -x, towards the
    robot: the posture the arm reaches with j1 = j3 = j5 = j7 = 0.
    """
    v.real("yaw", yaw)
    v.real("tilt", tilt)
    cy, sy = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    Ry_pi = np.diag([-1.0, 1.0, -1.0])
    ct, st = math.cos(-tilt), math.sin(-tilt)
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    return Rz @ Ry_pi @ Ry


def _arm_indices(model: mujoco.MjModel):
    qadr, dadr = [], []
    for i in range(1, 8):
        j = model.joint(f"j{i}")
        qadr.append(int(j.qposadr[0]))
        dadr.append(int(j.dofadr[0]))
    return np.array(qadr), np.array(dadr)


def solve_posture(model: mujoco.MjModel, p_target: np.ndarray, R_target: np.ndarray, *,
                  site: str = "tip", q_seed: np.ndarray | None = None,
                  q_nominal: np.ndarray | None = None, tol: float = 1e-9,
                  max_iter: int = 300, restarts: int = 20) -> np.ndarray:
    """Joint angles (7,) placing ``site`` at position ``p_target`` (3,) with rotation
    ``R_target`` (3, 3) in {w}, preferring postures near ``q_nominal``.

    Starts from ``q_seed`` (default: ``q_nominal``), then from up to ``restarts`` seeds drawn
    around the nominal posture with a fixed random generator (deterministic).

    Raises:
        ValueError: bad arguments, or no solution within joint limits (position error > 1e-6 m
            or rotation error > 1e-5 rad).
    """
    p_target = v.vector("p_target", p_target, 3)
    R_target = np.asarray(R_target, dtype=float)
    if R_target.shape != (3, 3) or not np.all(np.isfinite(R_target)) or \
            np.abs(R_target.T @ R_target - np.eye(3)).max() > 1e-9 or np.linalg.det(R_target) < 0:
        raise ValueError("R_target must be a (3, 3) rotation matrix")
    q_nom = NOMINAL_POSTURE if q_nominal is None else v.vector("q_nominal", q_nominal, 7)
    q0 = q_nom.copy() if q_seed is None else v.vector("q_seed", q_seed, 7).copy()
    sid = model.site(site).id
    rng = np.random.default_rng(12345)
    best = (np.inf, np.inf)
    for attempt in range(restarts + 1):
        seed = q0 if attempt == 0 else q_nom + rng.uniform(-1.0, 1.0, 7)
        q, err_p, err_r = _solve_from(model, sid, p_target, R_target, seed, q_nom, tol, max_iter)
        if err_p <= 1e-6 and err_r <= 1e-5:
            return q
        best = min(best, (err_p, err_r))
    raise ValueError(f"no posture reaches p_target={p_target.tolist()} with the requested "
                     f"rotation within joint limits (residual {best[0]:.2e} m, {best[1]:.2e} rad)")


def _solve_from(model, sid, p_target, R_target, q, q_nom, tol, max_iter):
    qadr, dadr = _arm_indices(model)
    lo = model.jnt_range[[model.joint(f"j{i}").id for i in range(1, 8)], 0]
    hi = model.jnt_range[[model.joint(f"j{i}").id for i in range(1, 8)], 1]
    data = mujoco.MjData(model)
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    err_p = err_r = np.inf
    for _ in range(max_iter):
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        p = data.site_xpos[sid]
        R = data.site_xmat[sid].reshape(3, 3)
        e = np.empty(6)
        e[:3] = p_target - p
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, (R_target @ R.T).ravel())
        mujoco.mju_quat2Vel(e[3:], quat, 1.0)
        err_p, err_r = np.linalg.norm(e[:3]), np.linalg.norm(e[3:])
        if err_p < tol and err_r < tol:
            break
        mujoco.mj_jacSite(model, data, jacp, jacr, sid)
        J = np.vstack([jacp[:, dadr], jacr[:, dadr]])
        # damping only far from the target; the posture pull only in the exact null space
        lam = 1e-6 + 1e-3 * min(1.0, err_p + err_r)
        Jpinv = J.T @ np.linalg.solve(J @ J.T + lam * np.eye(6), np.eye(6))
        N = np.eye(7) - np.linalg.pinv(J) @ J
        pull = 0.2 * (q_nom - q)
        dq = Jpinv @ e + N @ pull
        step = np.linalg.norm(dq)
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, lo + 1e-3, hi - 1e-3)
    return q, err_p, err_r
