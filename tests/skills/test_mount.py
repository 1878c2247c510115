"""The mounting skill (paper II) in the full scene: from force signals only, scored against
ground truth. Scenarios put the touchdown at chosen places on the head; the paper protocol
runs 20 random trials."""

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
    # sliding on the head the normal force stays in the paper's band, 1 +- 0.03 N
    assert 0.97 < r.metrics["fn_slide_min"] and r.metrics["fn_slide_max"] < 1.03


def test_slot_met_only_on_the_fourth_pass():
    # slot along world x, touchdown 3 mm to its -y side: passes along -x and +x run beside the
    # slot to the rim, pass 3 (-y) runs away from it, pass 4 (+y) crosses it
    r = scenario(0.0, (0.0, -0.003))
    assert r.success, r.failure
    assert r.metrics["search_passes"] == 4 and r.metrics["found_at"] == "pass 4"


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


def test_paper_protocol_twenty_trials_all_found_and_inserted_under_ten_seconds_median():
    table = screwsim.run_trials(range(20), task="mount", workers=2)
    assert table["drive_found"].all()
    assert table["inserted"].all(), table.loc[~table["inserted"], ["seed", "failure"]]
    assert table["mount_time_s"].median() <= 10.0
    # the normal force held on the head at rest after touchdown: the paper's 1 +- 0.03 N
    assert table["fn_settle_min"].min() > 0.97 and table["fn_settle_max"].max() < 1.03
    print("mount time median", table["mount_time_s"].median(), "max", table["mount_time_s"].max())


def test_mount_plot_has_the_force_and_the_path():
    from screwsim.plots import plot_mount

    r = screwsim.run_trial(seed=3, task="mount")
    fig = plot_mount(r)
    assert len(fig.axes) == 2
    assert len(fig.axes[0].lines) == 3 and len(fig.axes[1].lines) >= 2
