"""`screwsim validate`: the physics study's rows against their independent references."""

from __future__ import annotations

import json
import math

import pytest

from screwsim import ScrewSpec, validate
from screwsim.cli import main


@pytest.fixture(scope="module")
def rows():
    return {r.quantity: r for r in validate.run_validation(quick=True)}


def _row(rows, start):
    hits = [r for q, r in rows.items() if q.startswith(start)]
    assert len(hits) >= 1, (start, list(rows))
    return hits


def test_frictionless_holding_torque_is_load_times_lead(rows):
    (r,) = _row(rows, "holding torque at mu = 0")
    assert r.passed and abs(r.error) < 0.01


def test_clamp_at_a_torque_follows_iso_16047_across_friction_classes(rows):
    hits = _row(rows, "clamp at T = ")
    assert len(hits) == 3 and all(r.passed for r in hits), [(r.quantity, r.error) for r in hits]


def test_clamp_at_the_target_torque_does_not_depend_on_speed_or_timestep(rows):
    (spread,) = _row(rows, "clamp spread")
    assert spread.passed and spread.error < 0.02
    for r in _row(rows, "clamp at 0.5 N m: dt") + _row(rows, "snug-to-target angle: dt"):
        assert r.passed, (r.quantity, r.error)


def test_a_self_locking_screw_holds_and_one_below_the_threshold_backs_off(rows):
    (held,) = _row(rows, "self-locking: mu 0.080")
    assert held.passed and held.model < 1e-3
    (backs,) = _row(rows, "self-locking: mu 0.0201")
    # it turns back by itself (the rate is compared with the ODE in the row)
    assert backs.model > 0.01


def test_advance_per_revolution_is_the_pitch(rows):
    (r,) = _row(rows, "advance per revolution")
    assert r.passed


def test_joint_stiffness_is_reported_against_vdi_2230(rows):
    (r,) = _row(rows, "joint stiffness")
    assert r.expected == pytest.approx(validate.vdi2230_stiffness(ScrewSpec.paper()))
    assert 1e8 < r.expected < 1e9 and r.model > 0


def test_iso_16047_reference_reduces_to_the_lead_at_zero_friction():
    sc = ScrewSpec.paper()
    assert validate.iso16047_torque(100.0, sc, 0.0, 0.0) == pytest.approx(
        100.0 * sc.pitch / (2 * math.pi))


def test_the_cli_prints_the_table_writes_json_and_exits_one_on_a_failed_row(capsys, tmp_path,
                                                                             monkeypatch):
    fake = [validate.Row("a", "ref", 1.0, 1.0, 0.0, 0.01), validate.Row("b", "ref", 2.0, 1.0,
                                                                        1.0, 0.01)]
    monkeypatch.setattr(validate, "run_validation", lambda quick=False, progress=None: fake)
    out = tmp_path / "v.json"
    code = main(["validate", "--quick", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 1 and "FAIL" in text and "yes" in text
    data = json.loads(out.read_text())
    assert [r["passed"] for r in data["rows"]] == [True, False] and data["quick"] is True
    monkeypatch.setattr(validate, "run_validation", lambda quick=False, progress=None: fake[:1])
    assert main(["validate", "--quick", "--out", ""]) == 0
