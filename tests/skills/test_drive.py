"""The driving skill (paper III) in the full scene: the paper's driving protocol (task "drive",
3 iterations from an inserted start) and the whole job (task "fasten": mount, run to seat,
tighten), scored by ground truth and checked against classical screw mechanics."""

from __future__ import annotations

import math

import numpy as np
import pytest

import screwsim
from screwsim.trial import run_trials

# Twenty seeds each (drive seed 19 and fasten seed 11 have tests of their own below).
SEEDS = list(range(20))
FASTEN_SEEDS = list(range(20))


@pytest.fixture(scope="module")
def drive_table():
    return run_trials(SEEDS, task="drive", workers=2)


@pytest.fixture(scope="module")
def fasten_table():
    return run_trials(FASTEN_SEEDS, task="fasten", workers=2)


def test_paper_driving_protocol_three_iterations_in_every_trial(drive_table):
    t = drive_table
    assert t["success"].all(), t.loc[~t["success"], ["seed", "failure"]]
    assert (t["iterations"] >= 3).all()
    # paper: ~15 s per iteration; ours from a stroke planned on the wrist's whole range, at
    # 2.2 rad/s (joint 7 may turn at 2.36): measured mean 4.95 s over seeds 0-19, SPEC's
    # target 5 s
    assert t["mean_iteration_time_s"].mean() <= 5.0
    # a free screw advances one pitch per turn
    np.testing.assert_allclose(t["rundown_advance_per_turn_pitch"], 1.0, atol=0.01)
    # the axial force servo in steady torquing (0.1 s after a stroke starts to 0.05 s before
    # it ends): the paper's band is 5 +- 0.02 N; ours is reported, and typically within 0.2 N
    lo, hi = t["axial_force_min_n"], t["axial_force_max_n"]
    print(f"\naxial force band per trial: median [{lo.median():.3f}, {hi.median():.3f}] N, "
          f"extremes [{lo.min():.3f}, {hi.max():.3f}] N")
    print(f"tangential force per trial: median max |f| "
          f"{t['tangential_force_max_n'].median():.3f} N, RMS "
          f"{t['tangential_force_rms_n'].median():.3f} N")
    assert 4.8 < lo.median() and hi.median() < 5.2
    assert (lo > 3.0).all() and (hi < 7.5).all()
    # tangential: the paper's band is +-0.03 N; the strokes' soft admittance across the axis
    # keeps the blade on both slot walls. Measured over seeds 0-19 with the spin's Coulomb
    # stiction: median max 0.059 N (the peaks at a stroke's start, when the stuck screw
    # breaks away; in the cruise window at most 0.012 N), RMS 0.007 N. Not yet the paper's band.
    assert t["tangential_force_max_n"].median() < 0.08
    assert t["tangential_force_rms_n"].median() < 0.02
    # steady torquing proper: each stroke's constant-speed part from 0.2 s after its
    # acceleration (measured: 20/20 trials inside 5 +- 0.02 N, worst [4.991, 5.018] N;
    # tangential at most 0.012 N). One trial of slack: any change to the skill moves every
    # trial's path, and over 80 seeds 77 are inside (the others reach 5.021-5.08 N in the
    # window's first samples, the tail of a stroke's start; docs/CONTROL.md)
    clo, chi = t["axial_force_cruise_min_n"], t["axial_force_cruise_max_n"]
    inside = int(((clo >= 4.98) & (chi <= 5.02)).sum())
    print(f"steady (constant speed): axial median [{clo.median():.3f}, {chi.median():.3f}] N, "
          f"worst [{clo.min():.3f}, {chi.max():.3f}] N, {inside}/{len(t)} inside 5 +- 0.02 N; "
          f"tangential max {t['tangential_force_cruise_max_n'].max():.3f} N")
    assert inside >= len(t) - 1
    assert (clo > 4.9).all() and (chi < 5.1).all()
    # the same window of the true contact force (physics, unfiltered; measured over seeds
    # 0-19: median [4.993, 5.017] N, worst [4.968, 5.031] N)
    tlo, thi = t["axial_force_cruise_true_min_n"], t["axial_force_cruise_true_max_n"]
    inside_true = int(((tlo >= 4.98) & (thi <= 5.02)).sum())
    print(f"steady, true contact force: median [{tlo.median():.3f}, {thi.median():.3f}] N, "
          f"worst [{tlo.min():.3f}, {thi.max():.3f}] N, {inside_true}/{len(t)} inside")
    assert 4.98 <= tlo.median() and thi.median() <= 5.02
    assert (tlo > 4.9).all() and (thi < 5.1).all()
    assert (t["tangential_force_cruise_max_n"] <= 0.03).all()


def _press_peak(r) -> float:
    """The largest axial force the F/T sensor read during the first press (N, 1 kHz)."""
    names = [r.phases[i].name for i in r.signals["phase"]]
    press = np.array([n == "press" for n in names])
    return float(np.abs(r.signals["wrench"][press, 2]).max())


def test_the_first_press_lands_the_blade_softly_on_the_slot_floor():
    """Drive seed 37: pressed by the servo's own damping (kv 100) the blade falls onto the slot
    floor fast, hits it with tens of newtons, goes through the thin floor box and the trial
    diverges. The first press uses DriveParams.engage_force_gains (kv 250): measured peak at
    1 kHz 9.5 N here. (With the screw's spin friction as MuJoCo's soft constraint, the press
    with kv 100 peaked above 40 N on 18 of seeds 0-79 and diverged on one; with Coulomb
    stiction it peaks at ~15 N on this seed, so the counter-example is gone.)"""
    r = screwsim.run_trial(seed=37, task="drive", iterations=1, record_every=1)
    assert r.success, r.failure
    assert _press_peak(r) < 20.0


def test_drive_seed_19_survives_the_threads_breakaway():
    """Drive seed 19 at the stroke after the first return: with the thread's friction as
    MuJoCo's soft frictionloss constraint the screw let go at ~2.2 mN m and spun ahead of the
    blade (13 rad/s), the blade ended 2 mm inside the head and the trial 'diverged'. With
    Coulomb friction integrated implicitly (screwsim.thread) the screw breaks away at its
    capacity and follows the blade."""
    r = screwsim.run_trial(seed=19, task="drive")
    assert r.success, (r.failure, r.phases[-1].detail)


def test_fasten_seed_11_finds_the_slot_again_on_every_return():
    """Fasten seed 11, the run-down's ninth return: the blade comes back 1 deg and 0.4 mm off
    the slot and lands on the head's top; the realignment sweeps its yaw. With the thread's
    friction as MuJoCo's soft frictionloss constraint the loose screw crept along with the
    sweep and the trial ended 'lost_slot'; with Coulomb stiction it holds still and the blade
    drops in."""
    r = screwsim.run_trial(seed=11, task="fasten")
    assert r.success, (r.failure, r.phases[-1].name)


@pytest.mark.parametrize("seed", [4, 13])
def test_a_late_ft_signal_does_not_make_the_final_tightening_lift_the_head(seed):
    """Fasten with the F/T signal 5 ms late (tuning seeds 4 and 13): with the force axes
    decoupled in the final tightening, the decoupling fed the late wrench to the other axes,
    and at ~0.3 N m on the stiff clamp the blade began lifting the head (axial contact force
    swinging +-400 N): 'false_seating'. Not decoupled there, the screw seats at the target."""
    r = screwsim.run_trial(seed=seed, task="fasten",
                           sensor=screwsim.SensorConfig(latency=0.005))
    assert r.success, (r.failure, r.phases[-1].name, r.phases[-1].detail)


def test_with_the_papers_stiff_stroke_admittance_one_wall_pushes_the_head_sideways():
    """The mechanism behind DriveParams.stroke_admittance: with the paper's K_d = 4000 N s/m
    across the axis the blade cannot follow its drift across the slot, one wall carries the
    torque and the sensor reads its push (~0.5 N); the default soft admittance does not."""
    stiff = screwsim.DriveParams(stroke_admittance=screwsim.control.AdmittanceGains())
    r_stiff = screwsim.run_trial(seed=0, task="drive", iterations=1, params=stiff)
    r_soft = screwsim.run_trial(seed=0, task="drive", iterations=1)
    assert r_stiff.success and r_soft.success
    assert r_stiff.metrics["tangential_force_max_n"] > 0.3
    assert r_soft.metrics["tangential_force_max_n"] < 0.1


def test_fasten_mounts_and_seats_every_screw_at_the_target_torque(fasten_table):
    t = fasten_table
    assert t["success"].all(), t.loc[~t["success"], ["seed", "failure"]]
    assert t["inserted"].all() and t["seated"].all() and t["snug"].all()
    target = screwsim.DriveParams().target_torque
    # the overshoot past the target monitor's 10-tick hold: measured at most 6.5 % over seeds
    # 0-19 (0.533 N m), median 0.6 %
    assert (t["final_torque_nm"] >= target).all() and (t["final_torque_nm"] < 1.08 * target).all()
    # the run-down advance equals turns x pitch
    np.testing.assert_allclose(t["rundown_advance_per_turn_pitch"], 1.0, atol=0.01)
    print(f"\nfasten: median mount {t['mount_time_s'].median():.2f} s, mean iteration "
          f"{t['mean_iteration_time_s'].mean():.2f} s, median total "
          f"{t['sim_time_s'].median():.1f} s simulated")


def classical_tightening_torque(row, cfg: screwsim.SceneConfig) -> float:
    """Torque to turn a clamped screw (classical screw mechanics): the power-screw relation for
    the thread, T_t = F r_m (l + pi mu d_m sec a) / (pi d_m - mu l sec a), with the model's
    contact radius r_m = d_m / 2 and flank angle tan a = p / (2 (c1 - c2)), plus the head's
    bearing friction T_b = mu_b r_b F_b on the annulus' effective radius
    r_b = 2/3 (R^3 - r^3) / (R^2 - r^2)."""
    sc = cfg.screw
    F, r_m, F_b = row["clamp_force_n"], row["thread_contact_radius_m"], row["bearing_load_n"]
    d_m, mu, lead = 2 * r_m, cfg.thread_friction, sc.pitch
    sec_a = 1.0 / math.cos(math.atan(sc.pitch / (2 * (sc.major_radius - sc.minor_radius))))
    T_t = F * r_m * (lead + math.pi * mu * d_m * sec_a) / (math.pi * d_m - mu * lead * sec_a)
    R, r = sc.head_radius, min(1.07 * sc.major_radius, 0.95 * sc.head_radius)
    r_b = 2.0 / 3.0 * (R**3 - r**3) / (R**2 - r**2)
    return T_t + cfg.bearing_friction * r_b * F_b


def test_final_torque_against_clamp_force_follows_torque_tension(fasten_table):
    cfg = screwsim.SceneConfig()
    rel = []
    for _, row in fasten_table.iterrows():
        assert 150.0 < row["clamp_force_n"] < 400.0   # well inside the thread's 761 N
        T = classical_tightening_torque(row, cfg)
        rel.append(row["final_torque_nm"] / T - 1.0)
    rel = np.array(rel)
    print(f"\ntorque-tension: measured / classical - 1 in [{rel.min():+.3f}, {rel.max():+.3f}]")
    assert np.abs(rel).max() < 0.10


def test_drive_plot_shows_torque_angle_and_forces(tmp_path):
    r = screwsim.run_trial(seed=3, task="drive")
    fig = screwsim.plots.plot_drive(r)
    assert len(fig.axes) == 3
    fig.savefig(tmp_path / "drive.png")
    assert (tmp_path / "drive.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="torque_angle"):
        screwsim.plots.plot_drive(screwsim.run_trial(seed=0, task="hold",
                                                      duration=0.05))


def _pull_during_the_first_stroke(force_n):
    """inject: during the first stroke, pull the screwdriver up along the hole axis with
    ``force_n`` (through MuJoCo's xfrc_applied: the F/T sensor reads it as a contact force, so
    the axial servo backs off as it would from a blade riding up a worn slot); let go when the
    next phase starts (a pull left on would lift the blade off the head while it looks for the
    slot again: its force servo backs off from what it reads as contact)."""
    def inject(rec, scene):
        body = scene.model.body("screwdriver").id
        state = {"strokes": 0}

        def before(rec_, phase):
            if phase.label == "stroke":
                state["strokes"] += 1
            on = phase.label == "stroke" and state["strokes"] == 1
            scene.data.xfrc_applied[body, :3] = (0.0, 0.0, force_n if on else 0.0)
        rec.before_phase = before
    return inject


@pytest.mark.parametrize("pull, cams_out", [(8.0, True), (2.0, False)])
def test_a_blade_pulled_out_while_torquing_is_labelled_cam_out_never_success(pull, cams_out):
    """A net axial force too small to keep the blade in (the 5 N servo against an 8 N pull):
    the blade climbs out of the slot during the stroke and the trial ends as 'cam_out'. With a
    2 N pull (3 N net on the blade) the same trial drives on."""
    r = screwsim.run_trial(seed=0, task="drive", iterations=1,
                           inject=_pull_during_the_first_stroke(pull))
    if cams_out:
        assert not r.success and r.failure == "cam_out"
        assert [p.label for p in r.phases if p.name == "stroke"][-1] == "cam_out"
    else:
        assert r.success, r.failure
        assert r.metrics["iterations"] >= 1


@pytest.mark.parametrize("task", ["drive", "hold"])
def test_an_inject_hook_that_is_not_callable_is_a_type_error_naming_it(task):
    with pytest.raises(TypeError, match="inject must be None or a callable"):
        screwsim.run_trial(seed=0, task=task, inject=3)
