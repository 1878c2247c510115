"""The robustness study's machinery: its design, the Wilson interval, the table and plot from
a dataset, and the CLI (the study itself is long: `screwsim robustness`, quoted in the README)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from screwsim.cli import main
from screwsim.config import TrialConfig
from screwsim.robustness import FACTORS, TARGETS, RobustnessStudy, plot_robustness, report, wilson


def test_wilson_interval_against_the_closed_form_and_a_brute_force_inversion():
    # 0/10: the upper end solves p = z^2 / (n + z^2)
    z = 1.959963984540054
    assert wilson(0, 10) == (0.0, pytest.approx(z * z / (10 + z * z), rel=1e-12))
    lo, hi = wilson(95, 100)
    # brute force: the interval is the p whose score test |p_hat - p| / sqrt(p(1-p)/n) <= z
    ps = np.linspace(1e-6, 1 - 1e-6, 2_000_001)
    inside = ps[np.abs(0.95 - ps) / np.sqrt(ps * (1 - ps) / 100) <= z]
    assert lo == pytest.approx(inside.min(), abs=1e-6) and hi == pytest.approx(inside.max(), abs=1e-6)
    assert all(math.isnan(x) for x in wilson(0, 0))


def test_the_design_varies_one_factor_at_a_time_and_shares_the_base():
    study = RobustnessStudy(trials=3)
    pts = study.points()
    assert len(pts) == sum(len(f.values) for f in FACTORS.values()) + 1
    assert pts[-1][0] == "all"
    allcfg = pts[-1][2]
    assert allcfg.sensor.force_noise == (0.05,) * 3 and allcfg.sensor.latency == 0.005
    # the sensor faults together, on the default camera-grade estimate (6 mm disc, +-1 mm)
    assert allcfg.sensor.force_bias == (0.1,) * 3 and allcfg.protocol.estimate_error == 6e-3
    assert allcfg.protocol.estimate_error_shape == "disc"
    assert allcfg.protocol.estimate_error_z == 1e-3
    # along the estimate factor the error is exact (a circle); elsewhere the default disc
    shapes = {p[0]: p[2].protocol.estimate_error_shape for p in pts}
    assert shapes["estimate_error"] == "circle" and shapes["noise"] == "disc"
    # zero noise, zero bias and zero latency are the base: the same trials, one sweep
    keys = [p[2].key() for p in pts]
    assert len(set(keys)) == len(keys) - 2 and len(study.sweeps("x")) == len(set(keys))
    assert study.seeds == (0, 1, 2)
    t = RobustnessStudy(trials=1, targets_only=True).points()
    assert [p[0] for p in t] == ["base", *TARGETS, "all"]


@pytest.mark.parametrize("kw, match", [
    ({"trials": 0}, "trials"), ({"factors": ("noise", "wind")}, "factors"),
    ({"workers": 0}, "workers"), ({"first_seed": -1}, "first_seed"),
    ({"base": "fasten"}, "base"), ({"task": "dance"}, "task"),
])
def test_bad_designs_name_the_parameter(kw, match):
    with pytest.raises((ValueError, TypeError), match=match):
        RobustnessStudy(**kw)


def test_cli_runs_resumes_and_tables_a_small_study(capsys, tmp_path):
    out = tmp_path / "rs"
    argv = ["robustness", "--task", "hold", "--set", "options.duration=0.1", "--trials", "2",
            "--factors", "bias,latency", "--out", str(out), "--plot", str(tmp_path / "r.png"),
            "--csv", str(tmp_path / "r.csv"), "--no-progress"]
    assert main(argv) == 0
    first = capsys.readouterr().out
    # base (= bias 0 = latency 0), bias 0.1, 0.3, latency 2, 5, 10 ms, all together: 7 x 2
    assert "ran 14 trials (0 already done" in first
    assert main(argv) == 0
    again = capsys.readouterr().out
    assert "ran 0 trials (14 already done" in again
    assert "target point (a test needs >= 100 trials)" in again and "bias" in again
    import pandas as pd

    table = pd.read_csv(tmp_path / "r.csv")
    assert len(table) == 3 + 4 + 1 and (table["n"] == 2).all()
    assert (tmp_path / "r.png").stat().st_size > 10_000
    assert table.loc[table["factor"] == "latency", "shown"].tolist() == ["0 ms", "2 ms", "5 ms",
                                                                        "10 ms"]


def test_table_counts_the_failures_and_the_target_needs_100_trials(tmp_path):
    """A synthetic dataset written by the sweep's own writer: 100 trials at the noise target,
    4 of them failed; 2 at the base."""
    from screwsim.sweep import _write_atomic

    study = RobustnessStudy(trials=100, factors=("noise",), together=False)
    pts = {(n, v): c for n, v, c in study.points()}
    rows = []
    for seed in range(100):
        ok = seed >= 4
        cfg = pts[("noise", 0.05)]
        rows.append({"trial_id": f"a{seed}", "config_id": cfg.key(), "seed": seed,
                     "success": ok, "failure": None if ok else "lost_slot",
                     "mount_time_s": 9.0})
    for seed in range(2):
        rows.append({"trial_id": f"b{seed}", "config_id": pts[("noise", 0.0)].key(),
                     "seed": seed, "success": True, "failure": None, "mount_time_s": 8.0})
    _write_atomic(tmp_path, rows)
    table = study.table(tmp_path)
    r = table[table["value"] == 0.05].iloc[0]
    assert (r.n, r.successes, r.failures, r.target, r.meets_target) == (100, 96, "lost_slot 4",
                                                                        True, True)
    assert table[table["value"] == 0.0].iloc[0].n == 2
    assert (table[table["value"] == 0.1].n == 0).all()
    text = report(table)
    assert "target met" in text and "96.0 %" in text
    fig = plot_robustness(table)
    assert len([a for a in fig.axes if a.get_visible()]) == 1


def test_bad_cli_input_exits_2(capsys):
    assert main(["robustness", "--factors", "wind", "--trials", "1"]) == 2
    assert "factors" in capsys.readouterr().err
    assert main(["robustness", "--set", "sensor.latency=-1", "--trials", "1"]) == 2
    assert "sensor.latency" in capsys.readouterr().err
