"""Helpers for the control tests in the iiwa scene: postures, a plate frame and tick loops.

The blade's friction on the plate is the scene's own: frictionless MuJoCo contact plus the
screwsim.friction plugin's Coulomb law (MuJoCo's constraint friction makes a pressed blade hop;
see cpp/include/screwsim/sim/plugins.hpp).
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


def run_ticks(runner, phase, *, state, before_tick=None, duration=None):
    """Run a phase tick by tick, calling before_tick() (if given) before each."""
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
