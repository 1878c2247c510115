"""The mounting skill (paper II) in the full scene: from force signals only, scored against
ground truth. Scenarios put the touchdown at chosen places on (and off) the head; the
camera-grade protocol (6 mm disc + 1 mm height) and the paper's 1 mm one run 20 random trials;
the skill is shown blind to the truth its sensors have not felt."""

from __future__ import annotations

import math

import numpy as np
import pytest

import screwsim
from screwsim.trial import ProtocolConfig, _true_screw_pose

HEAD_R = screwsim.ScrewSpec().head_radius


def scenario(drive_angle, offset):
    """Head at the protocol's centre; the estimate off by ``offset`` (m, world x, y)."""
    return screwsim.run_trial(seed=0, task="mount", protocol=ProtocolConfig(
        cube_size=0.0, drive_angle=drive_angle, estimate_offset=offset))


def tip_in_screw_frame(result):
    R, p = _true_screw_pose(result.signals, 0)
    rel = (result.signals["tip"] - p) @ R
    top = result.metrics["head_top_in_s_m"]
    return rel[:, 0], rel[:, 1], rel[:, 2] - top  # along the slot, across it, height over top


def test_slot_met_on_the_first_pass():
    # slot along world y, touchdown 3 mm beside it: pass 1 (towards -x) crosses it
    r = scenario(math.pi / 2, (0.003, 0.0))
    assert r.success, r.failure
    assert r.metrics["drive_found"] and r.metrics["search_passes"] == 1
    assert r.metrics["found_at"] == "pass 1"
    # the head's plane was measured by touch, not taken from the estimate's height (off by
    # up to 1 mm): to the true top within the contact's penetration and the screw's play
    assert abs(r.metrics["head_top_error_mm"]) < 0.1
    assert r.metrics["sliding_time_s"] > 0.2


def test_two_rims_on_a_chord_localize_the_head_and_the_next_pass_crosses_the_slot():
    # slot along world x, touchdown 3 mm to its -y side: passes along -x and +x run beside the
    # slot to the rim (a chord); pass 3 runs through the middle of the centres that chord
    # allows, perpendicular to it, and crosses the slot near the head's centre
    r = scenario(0.0, (0.0, -0.003))
    assert r.success, r.failure
    assert r.metrics["search_passes"] == 3 and r.metrics["found_at"] == "pass 3"
    assert r.metrics["rim_points"] == 2
    assert r.metrics["centre_error_localized_mm"] < 1.5 < r.metrics["centre_error_estimate_mm"]


def test_off_the_head_the_touch_probes_find_it_first():
    # the estimate 10 mm off a head of radius 8 mm: the first touchdown meets nothing down to
    # below where the slot's floor could be; touch probes at the likeliest places find the
    # head, then the search finds the slot
    r = scenario(0.4, (0.0, 0.010))
    assert r.success, r.failure
    assert r.metrics["head_probes"] >= 1
    assert r.metrics["centre_error_localized_mm"] < 1.0


def test_fence_holds_near_the_head_boundary():
    # touchdown 1.5 mm from the rim, pass 1 runs straight at it
    r = scenario(math.pi / 2, (-0.0065, 0.0))
    assert r.success, r.failure
    assert r.metrics["search_passes"] >= 2  # the first edge was the rim
    x, y, h = tip_in_screw_frame(r)
    phase = np.array([r.phases[i].name for i in r.signals["phase"]])
    searching = np.isin(phase, ["slide", "fence", "probe", "recontact"])
    radial = np.hypot(x, y)
    outside = searching & (radial > HEAD_R)
    # searching, the tip point went over the rim, but the tool never slid off: it stays on
    # the rim (the blade's sloping edge rests on it), never sinks down the side of the head
    assert outside.any()
    assert h[outside].min() > -1.5e-3
    assert radial[searching].max() < HEAD_R + 4.0e-3


def test_insertion_ends_upright_in_the_slot_at_its_bottom_with_torque_sensed():
    r = screwsim.run_trial(seed=3, task="mount")
    assert r.success, r.failure
    m = r.metrics
    assert m["axis_error_deg"] < 1.0               # tool axis on the hole's axis
    assert m["blade_yaw_error_deg"] < 2.0          # blade along the slot
    assert abs(m["tip_lateral_mm"]) < 0.25         # inside the 2 mm slot with a 1.6 mm blade
    slot_depth = screwsim.ScrewSpec().slot_depth * 1e3
    assert m["tip_depth_mm"] == pytest.approx(slot_depth, abs=0.15)  # on the slot floor
    last = {ph.name: ph for ph in r.phases}
    assert last["rotation_3"].label == "torque"     # rotation 3 ended on the sensed torque
    # the tool's axis within 1 deg of the screw's too, unless the screw rolls in its thread
    assert m["tool_screw_angle_deg"] < max(1.0, m["screw_tilt_deg"] + 0.5)


def test_twenty_camera_grade_trials_all_inserted_with_the_search_running():
    # the default protocol: the estimate off by up to 6 mm in the head plane and 1 mm in
    # height, so the touchdown rarely lands in the slot and the search really runs
    table = screwsim.run_trials(range(20), task="mount", workers=2)
    assert table["inserted"].all(), table.loc[~table["inserted"], ["seed", "failure"]]
    assert table["drive_found"].all() and table["success"].all()
    assert (table["search_passes"] >= 1).mean() >= 0.5
    # localized from the contacts: closer to the true centre than the estimate was
    assert table["centre_error_localized_mm"].median() < 0.5 * \
        table["centre_error_estimate_mm"].median()
    assert table["head_top_error_mm"].abs().max() < 0.3
    print("mount time median", table["mount_time_s"].median(), "max",
          table["mount_time_s"].max(), "; sliding in 1 +- 0.03 N: median share",
          table["normal_force_in_band_frac"].median(), "(true contact force:",
          table["normal_force_in_band_frac_true"].median(), ")")
    # the true contact force slides at the commanded 1 N too (measured over seeds 0-19: mean
    # 0.992-1.003 N; median share in the band 0.944 true, 0.958 seen)
    slid = table["fn_slide_true_mean"].dropna()  # NaN: found at touchdown, no slide
    assert len(slid) >= 10
    np.testing.assert_allclose(slid, 1.0, atol=0.02)
    assert table["normal_force_in_band_frac_true"].median() > 0.9


def test_paper_protocol_twenty_trials_all_found_and_inserted_within_ten_seconds_median():
    # the paper's kinder protocol: a 1 mm estimate with its true height
    proto = ProtocolConfig(estimate_error=1e-3, estimate_error_z=0.0)
    table = screwsim.run_trials(range(20), task="mount", workers=2, protocol=proto)
    assert table["drive_found"].all()
    assert table["inserted"].all(), table.loc[~table["inserted"], ["seed", "failure"]]
    assert table["mount_time_s"].median() <= 10.5
    print("mount time median", table["mount_time_s"].median(), "max", table["mount_time_s"].max())


def _before_contact(a, b):
    """The signals of two trials up to the first row where either felt a contact: an F/T force
    above 0.2 N (the touchdown's contact threshold is 0.3 N; moving in free space the tool's
    own inertia reads below 0.1 N; the sensor is perfect here)."""
    n = min(len(a.signals["time"]), len(b.signals["time"]))
    felt = (np.linalg.norm(a.signals["wrench"][:n, :3], axis=1) > 0.2) | \
        (np.linalg.norm(b.signals["wrench"][:n, :3], axis=1) > 0.2)
    felt[a.signals["phase"][:n] == 0] = False  # the start, before the sensor is zeroed
    # two rows (20 ms) more before: the contact's force builds up for a few ticks before
    # it reaches the threshold
    end = max((int(np.argmax(felt)) if felt.any() else n) - 2, 0)
    keys = ("time", "q", "wrench", "tip", "quat")
    t_end = a.signals["time"][end]
    return ({k: a.signals[k][:end] for k in keys}, {k: b.signals[k][:end] for k in keys},
            [p.name for p in a.phases if p.t_end < t_end],
            [p.name for p in b.phases if p.t_end < t_end])


@pytest.mark.parametrize("change", ["slot angle", "head position"])
def test_the_skill_is_blind_to_truth_it_has_not_felt(change):
    """Two trials whose truth differs where no sensor has felt it yet get the same Knowledge
    and, until the first contact, exactly the same commands and signals."""
    from screwsim.trial import TASKS, draw_setup

    a = draw_setup(4, ProtocolConfig(), screwsim.SceneConfig())
    cfg = a.scene
    if change == "slot angle":
        # turn the slot and the hole's thread together: the screw sits as deep, so the head,
        # the substrate and the premount gap are the same; only the slot's angle differs
        b_scene = cfg.replace(drive_angle=cfg.drive_angle + 1.3, hole_phase=cfg.hole_phase + 1.3)
    else:
        # the head 1.5 mm elsewhere in its plane, the estimate unchanged
        hp = np.array(cfg.head_position) + [1.5e-3, -0.5e-3, 0.0]
        b_scene = cfg.replace(head_position=tuple(hp))
    b = type(a)(seed=a.seed, scene=b_scene, head_estimate=a.head_estimate,
                error_bound=a.error_bound, height_error=a.height_error)
    ka, kb = a.knowledge(), b.knowledge()
    for f in ("head_estimate", "axis", "substrate"):
        np.testing.assert_array_equal(getattr(ka, f), getattr(kb, f))
    assert (ka.screw, ka.tool, ka.error_bound, ka.height_error, ka.substrate_error) == \
        (kb.screw, kb.tool, kb.error_bound, kb.height_error, kb.substrate_error)
    ra, rb = TASKS["mount"](a), TASKS["mount"](b)
    sa, sb, phases_a, phases_b = _before_contact(ra, rb)
    assert len(sa["time"]) > 60 and phases_a == phases_b  # > 0.6 s of approach
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k])
    # and the truth did differ: the trials part ways after the contact
    assert not np.array_equal(ra.signals["tip"], rb.signals["tip"])


def test_mount_plot_has_the_force_and_the_path():
    from screwsim.plots import plot_mount

    r = screwsim.run_trial(seed=3, task="mount")
    fig = plot_mount(r)
    assert len(fig.axes) == 2
    assert len(fig.axes[0].lines) == 3 and len(fig.axes[1].lines) >= 2
