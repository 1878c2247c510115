"""Cost of one 1 kHz control tick: bare mj_step vs the C++ runner vs a pure-Python loop.

    python benchmarks/bench_runner.py [--seconds 2]

All advance the same scene (the default screwsim scene, arm holding a pose above the screw
head, `substeps` physics steps per tick) for the same simulated time, measured side by side
in one run, best of 3. Two controllers: a joint PD, and a task-space PD at the tip with
null-space damping (the shape of the skills' controllers). The Python loop does the same
maths in NumPy on MuJoCo's Python bindings. Printed, never asserted.
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

import screwsim
from screwsim import _core
from screwsim.kinematics import solve_ik, tool_down
from screwsim.sim import Simulation

KP, KD = 300.0, 30.0
KP_LIN, KD_LIN, KP_ROT, KD_ROT, D_NULL = 2000.0, 100.0, 200.0, 10.0, 2.0


def setup():
    sim = Simulation(screwsim.build_scene())
    p = np.array(sim.scene.config.head_position) + [0, 0, 0.02]
    R = tool_down(tilt=np.pi / 10)
    q = solve_ik(sim.model, p, R)
    sim.reset(q)
    return sim, q, p, R


def bare_python(sim, q, ticks, **_):
    m, d = sim.model, sim.data
    sim.reset(q)
    t = time.perf_counter()
    for _ in range(ticks * sim.runner.substeps):
        mujoco.mj_step(m, d)
    return time.perf_counter() - t


def bare_c(sim, q, ticks, **_):
    sim.reset(q)
    t = time.perf_counter()
    _core.step_bare(sim.model, sim.data, ticks * sim.runner.substeps)
    return time.perf_counter() - t


def runner_joint(sim, q, ticks, **_):
    sim.reset(q)
    c = _core.JointPDController(q_ref=q, kp=[KP] * 7, kd=[KD] * 7)
    t = time.perf_counter()
    sim.run(c, duration=ticks * sim.runner.control_period, log_every=10)
    return time.perf_counter() - t


def runner_task(sim, q, ticks, p, R):
    sim.reset(q)
    c = _core.PoseHoldController(p_ref=p, R_ref=R, kp_lin=KP_LIN, kd_lin=KD_LIN, kp_rot=KP_ROT,
                                 kd_rot=KD_ROT, d_null=D_NULL)
    t = time.perf_counter()
    sim.run(c, duration=ticks * sim.runner.control_period, log_every=10)
    return time.perf_counter() - t


def python_joint(sim, q, ticks, **_):
    m, d = sim.model, sim.data
    sim.reset(q)
    qa, da, sub = sim._qadr, sim._dadr, sim.runner.substeps
    t = time.perf_counter()
    for _ in range(ticks):
        for k in range(sub):
            mujoco.mj_step1(m, d)
            if k == 0:
                d.ctrl[:7] = KP * (q - d.qpos[qa]) - KD * d.qvel[da] + d.qfrc_bias[da]
            mujoco.mj_step2(m, d)
    return time.perf_counter() - t


def python_task(sim, q, ticks, p, R):
    m, d = sim.model, sim.data
    sim.reset(q)
    da, sub = sim._dadr, sim.runner.substeps
    sid = m.site("tip").id
    jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    M = np.zeros((m.nv, m.nv))
    quat, err_r = np.zeros(4), np.zeros(3)
    t = time.perf_counter()
    for _ in range(ticks):
        for k in range(sub):
            mujoco.mj_step1(m, d)
            if k == 0:
                mujoco.mj_jacSite(m, d, jacp, jacr, sid)
                J = np.vstack([jacp[:, da], jacr[:, da]])
                mujoco.mj_fullM(m, d, M)
                Ma = M[np.ix_(da, da)]
                qd = d.qvel[da]
                V = J @ qd
                mujoco.mju_mat2Quat(quat, (R @ d.site_xmat[sid].reshape(3, 3).T).ravel())
                mujoco.mju_quat2Vel(err_r, quat, 1.0)
                F = np.concatenate([KP_LIN * (p - d.site_xpos[sid]) - KD_LIN * V[:3],
                                    KP_ROT * err_r - KD_ROT * V[3:]])
                MinvJt = np.linalg.solve(Ma, J.T)
                Jbar = MinvJt @ np.linalg.inv(J @ MinvJt)
                N = np.eye(7) - J.T @ Jbar.T
                d.ctrl[:7] = J.T @ F + N @ (-D_NULL * qd) + d.qfrc_bias[da]
            mujoco.mj_step2(m, d)
    return time.perf_counter() - t


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per method")
    args = ap.parse_args()
    sim, q, p, R = setup()
    ticks = int(args.seconds / sim.runner.control_period)
    methods = {
        "bare mj_step in C (x substeps)": bare_c,
        "bare mj_step from Python": bare_python,
        "C++ runner + joint PD": runner_joint,
        "Python loop + NumPy joint PD": python_joint,
        "C++ runner + task-space PD": runner_task,
        "Python loop + NumPy task-space PD": python_task,
    }
    for f in methods.values():
        f(sim, q, 100, p=p, R=R)
    best = dict.fromkeys(methods, np.inf)
    for _ in range(3):
        for name, f in methods.items():
            best[name] = min(best[name], f(sim, q, ticks, p=p, R=R) / ticks)
    us = {k: v * 1e6 for k, v in best.items()}
    print(f"scene: default screwsim scene, timestep {sim.model.opt.timestep * 1e3:.2f} ms, "
          f"{sim.runner.substeps} substeps per 1 ms tick, arm holding a pose (no contact), "
          f"{args.seconds:g} s simulated, best of 3")
    print(f"{'method':<36}{'us/tick':>10}{'x real time':>14}")
    for name in methods:
        print(f"{name:<36}{us[name]:>10.2f}{1e3 / us[name]:>14.1f}")
    base = us["bare mj_step in C (x substeps)"]
    print(f"runner overhead over bare C stepping: joint PD "
          f"{100 * (us['C++ runner + joint PD'] / base - 1):+.1f} %, task-space PD "
          f"{100 * (us['C++ runner + task-space PD'] / base - 1):+.1f} %")
    print(f"runner speed-up over the Python loop: joint PD "
          f"{us['Python loop + NumPy joint PD'] / us['C++ runner + joint PD']:.1f}x, task-space PD "
          f"{us['Python loop + NumPy task-space PD'] / us['C++ runner + task-space PD']:.1f}x")


if __name__ == "__main__":
    main()
