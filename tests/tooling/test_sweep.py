"""Sweeps: the design, resuming, same seed same row, Dask, and a sweep killed with SIGKILL."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pandas as pd
import pytest
from screwsim.config import ConfigError, TrialConfig, run_config, trial_key
from screwsim.sweep import (
    _write_atomic,
    compact,
    finished_keys,
    load_results,
    load_sweep,
    run_sweep,
    trial_row,
)

SWEEP = """
[trial]
task = "hold"
options.duration = {duration}

[sweep]
seeds = {seeds}
workers = {workers}

[sweep.grid]
scene.thread_friction = [0.1, 0.2]
"""


def _file(tmp_path, name="s.toml", *, duration=0.05, seeds=3, workers=1, extra=""):
    f = tmp_path / name
    f.write_text(SWEEP.format(duration=duration, seeds=seeds, workers=workers) + extra)
    return f


def _comparable(df):
    return df.drop(columns=["wall_time_s"]).reset_index(drop=True)


def test_the_design_is_grid_times_zips_times_random_samples_times_seeds(tmp_path):
    f = _file(tmp_path, seeds="{start = 10, count = 2}", extra=textwrap.dedent("""
        [[sweep.zip]]
        scene.screw.size = ["M8", "M10"]
        scene.tool.blade_thickness = [1.2e-3, 1.6e-3]

        [sweep.random]
        samples = 3
        seed = 7
        protocol.estimate_error = {uniform = [0.0, 2e-3]}
        scene.thread_stiffness = {loguniform = [1e8, 1e9]}
        """))
    spec = load_sweep(f)
    assert spec.seeds == (10, 11) and spec.out == tmp_path / "s_results"
    points = spec.points()
    assert len(points) == 2 * 2 * 3 and len(spec.trials()) == 24
    sizes = {(c.scene.screw.name, c.scene.tool.blade_thickness) for _, c in points}
    assert sizes == {("M8", 1.2e-3), ("M10", 1.6e-3)}
    errs = [c.protocol.estimate_error for _, c in points]
    assert len(set(errs)) == 3 and all(0 <= e <= 2e-3 for e in errs)
    assert all(1e8 <= c.scene.thread_stiffness <= 1e9 for _, c in points)
    assert [c for _, c in load_sweep(f).points()] == [c for _, c in points]  # deterministic
    assert len({t.key for t in spec.trials()}) == 24


@pytest.mark.parametrize("extra, message", [
    ("[sweep.grid2]\n", "unknown key sweep.grid2; valid keys of sweep: seeds, out, workers"),
    ("[sweep.random]\nsamples = 2\nscene.tilt = {normal = [0, 1]}\n",
     "sweep.random.scene.tilt must be one of {uniform = [lo, hi]}"),
    ("[[sweep.zip]]\nscene.tilt = [0.1, 0.2]\nscene.timestep = [2.5e-4]\n",
     "sweep.zip[0]: the lists must be equally long"),
    ("[[sweep.zip]]\nscene.thread_friction = [0.3]\n",
     "sweep: scene.thread_friction is swept twice"),
])
def test_bad_sweep_tables_name_the_key(tmp_path, extra, message):
    with pytest.raises(ConfigError) as e:
        load_sweep(_file(tmp_path, extra=extra))
    assert str(e.value).startswith(message) and "\n" not in str(e.value)


def test_a_bad_value_on_an_axis_fails_before_anything_runs(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text('[sweep.grid]\nscene.thread_friction = [0.1, 9.0]\n')
    with pytest.raises(ConfigError, match=r"^scene.thread_friction must be a finite number in "
                       r"\[0.0, 2.0\], got 9.0 \(sweep point scene.thread_friction = 9.0\)$"):
        load_sweep(f)
    assert not (tmp_path / "s_results").exists()


def test_same_seed_same_row_and_a_second_run_skips_every_finished_trial(tmp_path):
    spec = load_sweep(_file(tmp_path))
    first = run_sweep(spec)
    assert (first.total, first.ran, first.skipped, first.errors) == (6, 6, 0, [])
    df = load_results(spec.out)
    assert len(df) == 6 and df["trial_id"].is_unique and df["success"].all()
    assert set(df["scene.thread_friction"]) == {0.1, 0.2} and set(df["seed"]) == {0, 1, 2}
    again = run_sweep(spec)
    assert (again.ran, again.skipped) == (0, 6)
    pd.testing.assert_frame_equal(load_results(spec.out), df)
    # the row of one trial is the row of the same (config, seed) run alone
    cfg = TrialConfig.from_dict({"options.duration": 0.05, "scene.thread_friction": 0.2})
    row = df[df["trial_id"] == trial_key(cfg, 1)].iloc[0]
    alone = run_config(cfg, seed=1).row()
    for k in ("success", "sim_time_s", "tip_drift_m", "force_norm_max_n"):
        assert row[k] == alone[k]
    assert row["config_id"] == cfg.key() and row["scene.thread_friction"] == 0.2


def test_local_processes_give_the_rows_of_one_process(tmp_path):
    one = load_sweep(_file(tmp_path))
    two = one.replace(workers=2, out=tmp_path / "two")
    run_sweep(one), run_sweep(two)
    pd.testing.assert_frame_equal(_comparable(load_results(two.out)),
                                  _comparable(load_results(one.out)))


def test_a_sweep_on_a_dask_cluster_gives_the_same_rows(tmp_path):
    from distributed import LocalCluster

    local = load_sweep(_file(tmp_path))
    run_sweep(local)
    with LocalCluster(n_workers=1, threads_per_worker=2, processes=False, protocol="tcp",
                      host="127.0.0.1", dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        spec = local.replace(scheduler=cluster.scheduler_address, out=tmp_path / "dask")
        report = run_sweep(spec)
    assert report.complete and report.ran == 6
    pd.testing.assert_frame_equal(_comparable(load_results(spec.out)),
                                  _comparable(load_results(local.out)))


def test_interrupted_writes_and_compaction_leftovers_never_show(tmp_path):
    spec = load_sweep(_file(tmp_path))
    cfg = spec.trials()[0].config
    rows = [trial_row(cfg, s) for s in (0, 1)]
    spec.out.mkdir()
    _write_atomic(spec.out, rows[:1])
    _write_atomic(spec.out, rows[1:])
    (spec.out / ".tmp-trials-0.parquet").write_bytes(b"PAR1 half a file")  # a killed write
    merged = compact(spec.out)
    # a kill between the compacted file's rename and the deletes leaves both: copy one back
    _write_atomic(spec.out, rows[:1])
    assert finished_keys(spec.out) == {r["trial_id"] for r in rows}
    df = load_results(spec.out)
    assert len(df) == 2 and df["trial_id"].is_unique and merged.exists()
    report = run_sweep(spec)  # resumes: the two are skipped, the stale tmp file is removed
    assert (report.skipped, report.ran) == (2, 4)
    assert not list(spec.out.glob(".tmp-*"))
    assert len(list(spec.out.glob("*.parquet"))) == 1 and len(load_results(spec.out)) == 6


def test_one_sweep_at_a_time_writes_a_dataset(tmp_path):
    import fcntl

    spec = load_sweep(_file(tmp_path))
    spec.out.mkdir()
    with open(spec.out / ".lock", "w") as f:
        fcntl.flock(f, fcntl.LOCK_EX)
        with pytest.raises(RuntimeError, match="another sweep is writing to"):
            run_sweep(spec)


def _data_rows(out) -> int:
    try:
        return len(finished_keys(out))
    except OSError:  # a file renamed while we list: look again
        return 0


def _sweep_then_kill(cmd, out, at_least: int, timeout: float = 90.0) -> int:
    p = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + timeout
        while _data_rows(out) < at_least and p.poll() is None:
            assert time.monotonic() < deadline, "the sweep wrote nothing in time"
            time.sleep(0.005)
    finally:
        os.killpg(p.pid, signal.SIGKILL)  # the driver and its worker processes, at once
        p.wait()
    return _data_rows(out)


def test_a_sweep_killed_with_sigkill_and_restarted_loses_and_duplicates_nothing(tmp_path):
    f = _file(tmp_path, duration=0.6, seeds=6, workers=2)  # 12 trials on 2 processes
    spec = load_sweep(f)
    reference = load_sweep(f, workers=1, out=tmp_path / "reference")
    run_sweep(reference)
    cmd = [sys.executable, "-m", "screwsim.cli", "sweep", str(f), "--no-progress"]
    after_first = _sweep_then_kill(cmd, spec.out, at_least=1)
    assert 1 <= after_first < 12, "the kill must land mid-sweep"
    after_second = _sweep_then_kill(cmd, spec.out, at_least=after_first + 1)
    assert after_first < after_second < 12
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    assert done.returncode == 0, done.stderr
    assert f"skipped {after_second} already done" in done.stdout
    got = load_results(spec.out)
    assert len(got) == 12 and got["trial_id"].is_unique
    pd.testing.assert_frame_equal(_comparable(got), _comparable(load_results(reference.out)))


def test_compaction_keeps_missing_values_missing(tmp_path):
    """pandas reads a missing string back as NaN: the compacted file must not store 'nan'."""
    from screwsim.sweep import _write_atomic, compact

    _write_atomic(tmp_path, [{"trial_id": "a", "config_id": "c", "seed": 0, "success": True,
                              "failure": None, "mount_time_s": 1.0}])
    _write_atomic(tmp_path, [{"trial_id": "b", "config_id": "c", "seed": 1, "success": False,
                              "failure": "lost_slot", "mount_time_s": None}])
    compact(tmp_path)
    df = load_results(tmp_path)
    assert len(list(tmp_path.glob("*.parquet"))) == 1
    assert df["failure"].isna().tolist() == [True, False] and df["failure"][1] == "lost_slot"
    assert "nan" not in df["failure"].astype(str).str.lower().tolist()[1:]
    assert df["mount_time_s"].isna().tolist() == [False, True]
