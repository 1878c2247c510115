"""Helpers for the control tests in the iiwa scene: postures, a plate frame, tick loops, and the
Coulomb friction model of MUJOCO-NOTES for the blade on the plate.

Why a friction model here: MuJoCo's own (elliptic, condim 3) friction makes a pressed blade hop
on the plate, at rest and sliding (raw force 0 .. 30 N around a 1 N command; MUJOCO-NOTES saw
the same on a free tool). The notes' remedy is frictionless contact (condim 1) plus Coulomb
friction -mu f_n v_t / max(|v_t|, v_eps) applied on the blade, which the F/T sensor then sees.
`CoulombFriction` does that per control tick from Python. It is a test fixture until the scene
provides its friction model (the lead's screwsim.friction work); docs/CONTROL.md reports the
force band under both models.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import screwsim
from screwsim import _core
from screwsim import control as C
from screwsim.kinematics import arm_indices, solve_ik, tool_down

# the substrate plate of the default scene: top face z = 0.391 m, |x - 0.3|, |y| < 0.03 m;
# the screw head (radius 8 mm) sits at (0.3, 0); these points are >= 15 mm from its axis
PLATE_TOP = 0.391
PLATE_POINT = (0.315, -0.015)
# {c}-like frame on the plate: x = world x, z into the plate (world -z)
PLATE_FRAME = C.TaskFrame.from_pose(np.diag([1.0, -1.0, -1.0]), [0.0, 0.0, 0.0], name="plate")


def arm_at(p, R, *, corner=False, scene_kw=None, **ik_kw):
    """A scene whose control point ({p}: the tip, or the tilted blade's lowest corner) is at p
    with the tool orientation R, at rest. Returns (scene, runner)."""
    scene = screwsim.build_scene(**(scene_kw or {}))
    m, d = scene.model, scene.data
    tool = scene.config.tool
    offset = np.array([tool.blade_width / 2 - tool.edge_radius, 0, 0]) if corner else np.zeros(3)
    q = solve_ik(m, p, R, offset=offset, **ik_kw)
    qadr, _ = arm_indices(m)
    d.qpos[qadr] = q
    d.qvel[:] = 0.0
    mujoco.mj_forward(m, d)
    runner = _core.Runner(m, d)
    runner.control_point = offset
    return scene, runner


def tilted_above_plate(gap, *, scene_kw=None, tilt=math.pi / 10):
    """Blade tilted by the paper's eta = pi/10, its lowest corner `gap` above the plate; the
    corner leads towards world +y."""
    return arm_at((*PLATE_POINT, PLATE_TOP + gap), tool_down(yaw=-math.pi / 2, tilt=tilt),
                  corner=True, scene_kw=scene_kw)


class CoulombFriction:
    """Frictionless MuJoCo contact between the blade and `others`, and Coulomb friction on the
    blade as an external wrench (xfrc_applied, seen by the F/T sensor), updated per tick."""

    def __init__(self, model, data, *, mu=0.3, v_eps=5e-4, others=("substrate",)):
        self.m, self.d, self.mu, self.v_eps = model, data, mu, v_eps
        self.blade = {model.geom(n).id for n in ("blade", "blade_edge_p", "blade_edge_n")}
        self.others = {model.geom(n).id for n in others}
        for g in self.blade | self.others:
            model.geom_condim[g] = 1
        self.body = model.body("screwdriver").id
        self.jacp = np.zeros((3, model.nv))
        self.jacr = np.zeros((3, model.nv))
        self.f6 = np.zeros(6)

    def __call__(self):
        m, d = self.m, self.d
        d.xfrc_applied[self.body] = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            pair = {int(c.geom1), int(c.geom2)}
            if not (pair & self.blade and pair & self.others):
                continue
            mujoco.mj_contactForce(m, d, i, self.f6)
            fn = self.f6[0]
            if fn <= 0.0:
                continue
            n, p = c.frame[:3], c.pos.copy()
            mujoco.mj_jac(m, d, self.jacp, self.jacr, p, self.body)
            v = self.jacp @ d.qvel
            vt = v - (v @ n) * n
            f = -self.mu * fn * vt / max(np.linalg.norm(vt), self.v_eps)
            d.xfrc_applied[self.body, :3] += f
            d.xfrc_applied[self.body, 3:] += np.cross(p - d.xipos[self.body], f)


def run_ticks(runner, phase, *, state, before_tick=None, duration=None):
    """Run a phase tick by tick, calling before_tick() before each (e.g. CoulombFriction)."""
    ctl = phase.controller(state=state)
    runner.begin(controller=ctl, monitors=list(phase.monitors),
                 duration=phase.duration if duration is None else duration)
    while True:
        if before_tick is not None:
            before_tick()
        if not runner.tick():
            break
    return C.PhaseResult(phase=phase, outcome=runner.outcome, log=C.Log(runner.log), controller=ctl)


def contact_monitor(threshold=0.2):
    """Ends a phase when the raw normal force on the tool (world +z) exceeds threshold (N)."""
    return _core.WrenchThresholdMonitor(label="contact", signal=_core.WrenchSignal.CONTROL_POINT_WORLD,
                                        component=2, threshold=threshold, above=True, hold_ticks=1)
