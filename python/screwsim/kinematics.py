"""Small inverse kinematics for setting up control phases and tests (never in the 1 kHz loop).

Damped least squares on MuJoCo's site Jacobian for the tip site {t} (or any site), with a
secondary task pulling the joints towards a nominal posture and the joint limits respected.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from . import _validate as v

#: The LBR iiwa 14 R820's maximum joint speeds A1..A7 (rad/s), from KUKA's data sheet:
#: 85, 85, 100, 75, 130, 135, 135 deg/s. The skills' phases end with the failure
#: "joint_velocity_limit" when a measured joint speed exceeds one (skills.base.Recorder).
JOINT_VELOCITY_LIMITS = np.radians([85.0, 85.0, 100.0, 75.0, 130.0, 135.0, 135.0])

# Elbow up, tool pointing down in front of the robot (j1 = j3 = j5 = j7 = 0).
NOMINAL_POSTURE = np.array([0.0, 0.55, 0.0, -1.45, 0.0, 1.15, 0.0])


def tool_down(*, yaw: float = 0.0, tilt: float = 0.0) -> np.ndarray:
    """R_WT, shape (3, 3), of a tool pointing down (tool z = world -z).

    The tool is turned by ``yaw`` (rad) about world z, then tilted by ``tilt`` (rad) about its
    own y axis (paper II-A, eta) so that the blade corner on its +x side (site ``tip_corner``)
    is the lowest point. At ``yaw = 0, tilt = 0`` the tool's x axis is world -x.
    """
    v.real("yaw", yaw)
    v.real("tilt", tilt)
    c, s = math.cos(yaw), math.sin(yaw)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    flip = np.diag([-1.0, 1.0, -1.0])  # pi about y: z down, x towards the robot
    ct, st = math.cos(-tilt), math.sin(-tilt)
    Ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    return Rz @ flip @ Ry


def arm_indices(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """qpos and dof addresses of joints j1..j7, each shape (7,)."""
    qadr, dadr = [], []
    for i in range(1, 8):
        j = model.joint(f"j{i}")
        qadr.append(int(j.qposadr[0]))
        dadr.append(int(j.dofadr[0]))
    return np.array(qadr), np.array(dadr)


def site_pose(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray, *,
              site: str = "tip", offset=(0.0, 0.0, 0.0)) -> tuple[np.ndarray, np.ndarray]:
    """(p_WP (3,), R_WP (3, 3)) of the point ``offset`` (m, in the site frame) at joints q.

    Writes q into ``data.qpos`` and runs forward kinematics (and mj_comPos, for mj_jac).
    """
    qadr, _ = arm_indices(model)
    data.qpos[qadr] = v.vector("q", q, 7)
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)  # cdof, needed by mj_jac
    sid = model.site(site).id
    R = data.site_xmat[sid].reshape(3, 3).copy()
    return data.site_xpos[sid] + R @ np.asarray(offset, float), R


def solve_ik(model: mujoco.MjModel, p_target, R_target, *, site: str = "tip",
             offset=(0.0, 0.0, 0.0), q_seed=None, q_nominal=None, tol: float = 1e-10,
             max_iter: int = 400, restarts: int = 16) -> np.ndarray:
    """Joint angles (7,) placing the point ``offset`` (3,), m, of ``site`` at p_target (3,), m,
    with the site's orientation R_target (3, 3).

    Starts from ``q_seed`` (default: ``q_nominal``, itself defaulting to NOMINAL_POSTURE), then
    from ``restarts`` deterministic random postures. Raises ``ValueError`` if none reaches
    ``tol`` (squared pose error, m^2 + rad^2) within the joint limits.
    """
    p_target = v.vector("p_target", p_target, 3)
    R_target = np.asarray(R_target, float)
    if R_target.shape != (3, 3):
        raise ValueError(f"R_target must have shape (3, 3), got {R_target.shape}")
    q_nom = NOMINAL_POSTURE if q_nominal is None else v.vector("q_nominal", q_nominal, 7)
    first = q_nom.copy() if q_seed is None else v.vector("q_seed", q_seed, 7).copy()
    jids = [model.joint(f"j{i}").id for i in range(1, 8)]
    lo, hi = model.jnt_range[jids, 0], model.jnt_range[jids, 1]
    rng = np.random.default_rng(0)
    seeds = [first] + [q_nom + rng.uniform(-0.8, 0.8, 7) for _ in range(restarts)]
    data = mujoco.MjData(model)
    best = (np.inf, None)
    for seed in seeds:
        q, err = _dls(model, data, p_target, R_target, site, offset, np.clip(seed, lo, hi), q_nom,
                      lo, hi, tol, max_iter)
        if err < tol:
            return q
        best = min(best, (err, q), key=lambda b: b[0])
    raise ValueError(f"solve_ik found no solution: squared pose error {best[0]:.3g} > tol {tol:.3g}")


def _dls(model, data, p_target, R_target, site, offset, q, q_nom, lo, hi, tol, max_iter):
    _, dadr = arm_indices(model)
    sid = model.site(site).id
    body = model.site_bodyid[sid]
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    err = np.inf
    for _ in range(max_iter):
        p, R = site_pose(model, data, q, site=site, offset=offset)
        e = np.concatenate([p_target - p, _rot_error(R_target, R)])
        err = float(e @ e)
        if err < tol:
            break
        mujoco.mj_jac(model, data, jacp, jacr, p, body)
        J = np.vstack([jacp[:, dadr], jacr[:, dadr]])
        lam = 1e-6 + 1e-2 * min(err, 1.0)
        dq = J.T @ np.linalg.solve(J @ J.T + lam * np.eye(6), e)
        # secondary task: towards the nominal posture, in the null space of J
        Jp = J.T @ np.linalg.solve(J @ J.T + 1e-9 * np.eye(6), J)
        dq += 0.1 * (np.eye(7) - Jp) @ (q_nom - q)
        step = np.max(np.abs(dq))
        if step > 0.3:
            dq *= 0.3 / step
        q = np.clip(q + dq, lo + 1e-3, hi - 1e-3)
    return q, err


def _rot_error(R_target: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Rotation vector e (3,) with exp([e]x) R = R_target, in the world frame."""
    Re = R_target @ R.T
    c = np.clip((np.trace(Re) - 1.0) / 2.0, -1.0, 1.0)
    w = np.array([Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]])
    angle = math.acos(c)
    if angle < 1e-9:
        return 0.5 * w
    if angle > math.pi - 1e-6:
        # near pi: axis from the symmetric part
        M = (Re + np.eye(3)) / 2.0
        axis = np.sqrt(np.clip(np.diag(M), 0.0, None))
        k = int(np.argmax(axis))
        axis = M[:, k] / math.sqrt(max(M[k, k], 1e-300))
        return angle * axis / np.linalg.norm(axis)
    return angle * w / (2.0 * math.sin(angle))
