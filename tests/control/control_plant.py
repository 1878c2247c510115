"""A 7-DOF linear "robot" without MuJoCo, to test the control laws against analytic oracles.

    M qdd = tau - bias + J^T F_ext(x, v),      x = [p; r] = x0 + J q,  v = J qd

with constant M (SPD, coupled) and J (6x7, full rank): a point mass seen through a constant
linear map, whose task-space dynamics are exactly Lambda xdd = F (Lambda = (J M^-1 J^T)^-1).
The orientation of {p} is R = exp([r]x); the tests keep rotations about one fixed axis or small.
The torque is held over a control tick and the plant integrated with `substeps` semi-implicit
Euler steps per tick, the external force re-evaluated each substep.
"""

from __future__ import annotations

import numpy as np
from screwsim import _core


def _exp(r):
    return _core.rotation_exp(r)


class LinearPlant:
    def __init__(self, *, M=None, J=None, seed=0, bias=None, disturbance=None, substeps=10,
                 tau_max=1e6):
        rng = np.random.default_rng(seed)
        if M is None:
            A = rng.normal(size=(7, 7))
            M = A @ A.T / 7 + np.diag(rng.uniform(0.5, 2.0, 7))
        if J is None:
            J = np.hstack([np.eye(6), np.zeros((6, 1))]) + 0.3 * rng.normal(size=(6, 7))
        self.M, self.J = np.asarray(M, float), np.asarray(J, float)
        self.Minv = np.linalg.inv(self.M)
        self.bias = np.zeros(7) if bias is None else np.asarray(bias, float)
        # unmodelled generalized force (not in `bias` the controller sees)
        self.disturbance = np.zeros(7) if disturbance is None else np.asarray(disturbance, float)
        self.q = np.zeros(7)
        self.qd = np.zeros(7)
        self.t = 0.0
        self.substeps = substeps
        self.tau_max = np.full(7, tau_max)
        self.external = lambda x, v, t: np.zeros(6)
        self.F_ext = np.zeros(6)

    @property
    def x(self):
        return self.J @ self.q

    @property
    def v(self):
        return self.J @ self.qd

    def state(self):
        x, _v = self.x, self.v
        return _core.make_robot_state(
            q=self.q, qd=self.qd, M=self.M, bias=self.bias, J_WP=self.J, Jdot_qd_WP=np.zeros(6),
            p_WP=x[:3], R_WP=_exp(x[3:]), F_ext_P_W=self.F_ext, q_min=np.full(7, -10.0),
            q_max=np.full(7, 10.0), tau_max=self.tau_max, time=self.t)

    def step(self, tau, dt):
        h = dt / self.substeps
        for _ in range(self.substeps):
            self.F_ext = np.asarray(self.external(self.x, self.v, self.t), float)
            qdd = self.Minv @ (tau - self.bias - self.disturbance + self.J.T @ self.F_ext)
            self.qd = self.qd + h * qdd
            self.q = self.q + h * self.qd
            self.t += h
        self.F_ext = np.asarray(self.external(self.x, self.v, self.t), float)

    def run(self, controller, duration, dt=1e-3, record=None):
        """Run controller (reset at start) for duration; returns dict of arrays per tick."""
        rows = {"t": [], "x": [], "v": [], "tau": [], "F": [], "aux": []}
        self.F_ext = np.asarray(self.external(self.x, self.v, self.t), float)
        s = self.state()
        controller.reset(s)
        n = round(duration / dt)
        for _ in range(n):
            s = self.state()
            tau = controller.compute(s, dt)
            rows["t"].append(self.t)
            rows["x"].append(self.x)
            rows["v"].append(self.v)
            rows["tau"].append(tau)
            rows["F"].append(self.F_ext.copy())
            rows["aux"].append(controller.aux())
            self.step(tau, dt)
        return {k: np.array(v) for k, v in rows.items()}
