"""The control library on the iiwa in MuJoCo: line tracking, pressing and sliding on the plate,
touchdown under impedance, a full turn about the tool axis with and without null-space control,
and a bumpless switch on the real arm."""

from __future__ import annotations

import math

import numpy as np
import pytest
from control_arm import (
    PLATE_FRAME,
    arm_at,
    contact_monitor,
    run_ticks,
    tilted_above_plate,
)
from screwsim import _core
from screwsim import control as C
from screwsim.kinematics import tool_down

SLIDE_MODES = ("position", "position", "force", "position", "position", "position")


@pytest.mark.parametrize("dynamics, orientation", [("operational_space", "rotation_vector"),
                                                   ("pseudoinverse", "euler_zyx")])  # the paper's
def test_tip_tracks_a_5cm_line_at_2cm_per_s_within_half_a_millimetre(dynamics, orientation):
    _scene, runner = arm_at((0.3, -0.02, 0.45), tool_down(), corner=False)
    state = C.new_state()
    kw = {"dynamics": dynamics, "orientation": orientation}
    C.run_phase(runner, C.Phase(duration=0.3, **kw), state=state)
    line = C.Phase(motion=C.Motion.line(direction=(1, 0, 0), distance=0.05, speed=0.02, blend=0.1),
                   duration=2.8, **kw)
    res = C.run_phase(runner, line, state=state)
    t = res.log.time - res.log.time[0]
    p_ref, _ = res.reference_W(t)
    err = np.linalg.norm(res.log.p_WP - p_ref, axis=1)
    assert err.max() < 0.5e-3
    assert res.log.p_WP[-1, 0] - res.log.p_WP[0, 0] == pytest.approx(0.05, abs=0.5e-3)
    assert res.log.orientation_error.max() < 1e-3


def press_and_slide(*, filter_hz=20.0):
    """Touch the plate slowly, press 1 N, slide 3 cm along +y at 5 mm/s (blade tilted pi/10),
    against the scene's Coulomb friction (mu = 0.3)."""
    scene, runner = tilted_above_plate(0.0002)
    hook = None
    state = C.new_state()
    common = {"frame": PLATE_FRAME, "force_filter_hz": filter_hz}
    run_ticks(runner, C.Phase(duration=0.3, **common), state=state, before_tick=hook)
    approach = C.Phase(motion=C.Motion.line(direction=(0, 0, 1), distance=0.002, speed=2e-4,
                                            blend=0.05),
                       monitors=(contact_monitor(),), duration=5.0, **common)
    a = run_ticks(runner, approach, state=state, before_tick=hook)
    assert a.outcome.label == "contact"
    press = C.Phase(modes=SLIDE_MODES, force=(0, 0, 1.0, 0, 0, 0), force_ramp=0.3, duration=1.0,
                    **common)
    run_ticks(runner, press, state=state, before_tick=hook)
    slide = C.Phase(modes=SLIDE_MODES, force=(0, 0, 1.0, 0, 0, 0),
                    motion=C.Motion.line(direction=(0, -1, 0), distance=0.03, speed=0.005,
                                         blend=0.1),
                    duration=6.1, **common)
    return run_ticks(runner, slide, state=state, before_tick=hook)


def test_pressing_and_sliding_on_the_plate_holds_the_normal_force_at_1_N_within_0_03_N():
    res = press_and_slide()
    lg = res.log
    t = lg.time - lg.time[0]
    steady = (t > 0.5) & (t < 6.0)      # after the start transient, before the stop
    f_seen = -lg.rho_F[steady, 2]       # filtered (20 Hz) normal force the servo sees
    assert np.abs(f_seen - 1.0).max() < 0.03
    f_raw = lg.F_ext_P_W[steady, 2]     # raw sensor, world +z
    assert np.abs(f_raw - 1.0).max() < 0.03
    # it really slid 3 cm along +y, on the plate, against Coulomb friction mu f_n
    assert lg.p_WP[-1, 1] - lg.p_WP[0, 1] == pytest.approx(0.03, abs=0.5e-3)
    assert lg.F_ext_P_W[steady, 1].mean() == pytest.approx(-0.3, abs=0.01)
    print(f"slide band, filtered: [{f_seen.min():.4f}, {f_seen.max():.4f}] N, "
          f"raw: [{f_raw.min():.4f}, {f_raw.max():.4f}] N")


@pytest.mark.parametrize("gap, scene_kw", [(0.0002, None), (0.00025, None),
                                           (0.0002, {"timestep": 1e-3})])
def test_touchdown_impact_under_impedance_peaks_below_three_times_the_steady_force(gap, scene_kw):
    # paper II-A: PID descent (eq. 1) until contact, then impedance along the normal (eq. 2-3)
    # with the equilibrium 20 mm below the surface: steady k_s * 0.02 = 1 N
    scene, runner = tilted_above_plate(gap, scene_kw=scene_kw)
    hook = None
    state = C.new_state()
    run_ticks(runner, C.Phase(frame=PLATE_FRAME, duration=0.3), state=state, before_tick=hook)
    approach = C.Phase(frame=PLATE_FRAME, monitors=(contact_monitor(),), duration=5.0,
                       motion=C.Motion.line(direction=(0, 0, 1), distance=0.002, speed=2e-4,
                                            blend=0.05))
    a = run_ticks(runner, approach, state=state, before_tick=hook)
    assert a.outcome.label == "contact"
    soften = C.Phase(frame=PLATE_FRAME, modes=("position", "position", "impedance", "position",
                                               "position", "position"),
                     motion=C.Motion.hold(offset=(0, 0, 0.02, 0, 0, 0)), duration=2.0)
    b = run_ticks(runner, soften, state=state, before_tick=hook)
    raw = np.concatenate([a.log.F_ext_P_W[:, 2], b.log.F_ext_P_W[:, 2]])
    seen = np.concatenate([-a.log.rho_F[:, 2], -b.log.rho_F[:, 2]])
    t = b.log.time - b.log.time[0]
    steady = seen[len(a.log):][t > 1.5].mean()
    assert steady == pytest.approx(1.0, abs=0.01)
    assert raw.max() < 3.0 * steady
    assert seen.max() < 3.0 * steady
    print(f"touchdown: steady {steady:.4f} N, peak raw {raw.max():.3f} N, filtered {seen.max():.3f} N")


def full_turn(posture: bool):
    """Tool pointing up at (0.2, 0, 1.35), turned 2 pi about its axis at 1 rad/s from rest; the
    start posture loads j7 (j1 = -2.16, j7 = -1.65 rad; every joint >= 10 % from its limits)."""
    Rz = lambda a: _core.rotation_exp([0, 0, a])
    scene0, _ = arm_at((0.2, 0.0, 1.35), np.eye(3), q_seed=np.array([0, -0.5, 0, -1.0, 0, -0.5, 0]),
                       q_nominal=np.zeros(7))
    q0 = scene0.data.qpos[:7].copy()
    seed = q0 + np.array([-2.0, 0, 0, 0, 0, 0, 2.0 - math.pi])
    scene, runner = arm_at((0.2, 0.0, 1.35), Rz(-math.pi), q_seed=seed, q_nominal=seed)
    ns = C.NullSpace(posture=posture)
    state = C.new_state()
    turn = C.Phase(motion=C.Motion.rotation(axis=(0, 0, 1), angle=2 * math.pi, speed=1.0, blend=0.5),
                   monitors=(_core.JointLimitMonitor(label="joint_limit", margin=0.05),),
                   null_space=ns, duration=2 * math.pi + 1.0)
    res = C.run_phase(runner, turn, state=state)
    m = scene.model
    lo, hi = m.jnt_range[:7, 0], m.jnt_range[:7, 1]
    margin = np.minimum(res.log.q - lo, hi - res.log.q) / (hi - lo)
    R = res.log.R_WP()
    yaw = np.unwrap(np.arctan2(R[:, 1, 0], R[:, 0, 0]))
    return res, margin, yaw[-1] - yaw[0]


def test_full_turn_about_the_tool_axis_fails_on_a_joint_limit_without_null_space_control():
    res, _margin, turned = full_turn(posture=False)
    assert res.outcome.label == "joint_limit"
    assert turned < 2 * math.pi - 0.05  # stopped 0.05 rad (3 deg) from j7's limit, turn unfinished


def test_full_turn_about_the_tool_axis_keeps_every_joint_10_percent_from_its_limits_with_it():
    res, margin, turned = full_turn(posture=True)
    assert res.outcome.label == "duration"
    assert turned == pytest.approx(2 * math.pi, abs=0.01)
    assert margin.min() >= 0.10
    assert res.log.position_error.max() < 2e-3  # the posture term does not disturb the task
    print(f"full turn with null space: min joint margin {margin.min():.3f} of the range")


def test_switching_from_sliding_to_a_virtual_wall_on_the_arm_has_no_torque_jump():
    def run(share):
        sc, rn = tilted_above_plate(0.0002)
        hk = None
        st = C.new_state()
        run_ticks(rn, C.Phase(frame=PLATE_FRAME, duration=0.3), state=st, before_tick=hk)
        run_ticks(rn, C.Phase(frame=PLATE_FRAME, monitors=(contact_monitor(),), duration=5.0,
                              motion=C.Motion.line(direction=(0, 0, 1), distance=0.002,
                                                   speed=2e-4, blend=0.05)),
                  state=st, before_tick=hk)
        run_ticks(rn, C.Phase(frame=PLATE_FRAME, modes=SLIDE_MODES, force=(0, 0, 1, 0, 0, 0),
                              force_ramp=0.3, duration=1.0), state=st, before_tick=hk)
        a = run_ticks(rn, C.Phase(frame=PLATE_FRAME, modes=SLIDE_MODES, force=(0, 0, 1, 0, 0, 0),
                                  motion=C.Motion.line(direction=(0, -1, 0), distance=0.01,
                                                       speed=0.005, blend=0.05),
                                  duration=1.0), state=st, before_tick=hk)  # stopped mid-slide
        wall = C.Phase.virtual_wall(PLATE_FRAME, duration=0.5, blend_time=0.02 if share else 0.0)
        b = run_ticks(rn, wall, state=st if share else None, before_tick=hk)
        jump = np.abs(b.log.tau[0] - a.log.tau[-2]).max()
        per_tick = np.abs(np.diff(a.log.tau[-100:-1], axis=0)).max()
        return jump, per_tick

    jump, per_tick = run(True)
    jump_fresh, _ = run(False)
    assert jump < 3 * per_tick + 1e-3
    assert jump_fresh > 10 * jump
