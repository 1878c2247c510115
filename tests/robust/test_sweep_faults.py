"""A sweep's dataset with a damaged file: a resumed sweep moves the file to quarantine/ and
runs its trials again (each trial exactly once in the end), the readers skip it and change
nothing, a compaction never deletes it; and a sweep with no seeds is refused."""

from __future__ import annotations

import subprocess
import sys

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from screwsim.config import ConfigError, TrialConfig
from screwsim.sweep import (
    QUARANTINE,
    CorruptResultWarning,
    SweepSpec,
    _data_files,
    _write_atomic,
    compact,
    finished_keys,
    load_results,
    load_sweep,
    run_sweep,
)

SWEEP = """
[trial]
task = "hold"
options.duration = 0.05

[sweep]
seeds = {seeds}
workers = 1

[sweep.grid]
scene.thread_friction = [0.1, 0.2]
"""


def _damage_truncated(data: bytes) -> bytes:
    return data[: len(data) // 2]


def _damage_empty(data: bytes) -> bytes:
    return b""


def _damage_garbage(data: bytes) -> bytes:
    return bytes((i * 37 + 11) % 256 for i in range(len(data)))


def _damage_garbage_between_magic_bytes(data: bytes) -> bytes:
    """Parquet's magic at both ends, a footer length that points into garbage."""
    return b"PAR1" + _damage_garbage(data)[8:] + b"PAR1"


def _damage_no_trial_id(data: bytes) -> bytes:
    """A whole, readable Parquet table, but not a result file (no trial_id column)."""
    sink = pa.BufferOutputStream()
    pq.write_table(pa.table({"x": [1.0, 2.0]}), sink)
    return sink.getvalue().to_pybytes()


DAMAGES = {f.__name__.removeprefix("_damage_"): f for f in (
    _damage_truncated, _damage_empty, _damage_garbage, _damage_garbage_between_magic_bytes,
    _damage_no_trial_id)}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """A complete 6-trial sweep (2 points x 3 seeds): its spec file and its rows."""
    folder = tmp_path_factory.mktemp("reference")
    f = folder / "s.toml"
    f.write_text(SWEEP.format(seeds=3))
    spec = load_sweep(f)
    assert run_sweep(spec).complete
    return f, load_results(spec.out)


def _one_file_per_trial(reference, out):
    """The reference's rows written as one file each (as an interrupted sweep leaves them),
    in the reference's row order."""
    _, df = reference
    out.mkdir()
    return [_write_atomic(out, [row]) for row in df.to_dict("records")]


def _comparable(df):
    return df.drop(columns=["wall_time_s"]).reset_index(drop=True)


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_resumed_sweep_quarantines_an_unreadable_file_and_reruns_its_trial(
        reference, tmp_path, damage):
    f, expected = reference
    spec = load_sweep(f, out=tmp_path / "out")
    files = _one_file_per_trial(reference, spec.out)
    victim = files[2]
    damaged = DAMAGES[damage](victim.read_bytes())
    victim.write_bytes(damaged)
    with pytest.warns(CorruptResultWarning, match=f"{victim.name}: not a readable result file "
                      r"\(.+\); moved to .*quarantine.*, its trials run again") as record:
        report = run_sweep(spec)
    assert len(record) == 1
    dest = spec.out / QUARANTINE / victim.name
    assert report.quarantined == [dest] and dest.read_bytes() == damaged  # kept, as it was
    assert (report.total, report.skipped, report.ran, report.errors) == (6, 5, 1, [])
    assert report.complete and not victim.exists()
    got = load_results(spec.out)
    assert len(got) == 6 and got["trial_id"].is_unique
    pd.testing.assert_frame_equal(_comparable(got), _comparable(expected))
    assert _data_files(spec.out) == [next(spec.out.glob("compacted-*.parquet"))]


def test_several_damaged_files_are_all_quarantined_in_one_resume(reference, tmp_path):
    f, expected = reference
    spec = load_sweep(f, out=tmp_path / "out")
    files = _one_file_per_trial(reference, spec.out)
    damaged = dict(zip(files[1::2], ("truncated", "empty", "garbage")))
    for file, damage in damaged.items():
        file.write_bytes(DAMAGES[damage](file.read_bytes()))
    with pytest.warns(CorruptResultWarning) as record:
        report = run_sweep(spec)
    assert len(record) == 3
    assert report.quarantined == [spec.out / QUARANTINE / p.name for p in damaged]
    assert (report.skipped, report.ran) == (3, 3)
    got = load_results(spec.out)
    assert len(got) == 6 and got["trial_id"].is_unique
    pd.testing.assert_frame_equal(_comparable(got), _comparable(expected))


def test_the_readers_skip_an_unreadable_file_with_a_warning_and_change_nothing(reference,
                                                                               tmp_path):
    _, expected = reference
    out = tmp_path / "out"
    files = _one_file_per_trial(reference, out)
    files[0].write_bytes(b"")
    before = sorted(p.name for p in out.iterdir())
    with pytest.warns(CorruptResultWarning, match=f"{files[0].name}: not a readable result "
                      r"file \(.+\); skipped \(a sweep on this dataset moves it to quarantine/"):
        keys = finished_keys(out)
    assert keys == set(expected["trial_id"][1:])
    with pytest.warns(CorruptResultWarning, match="skipped"):
        df = load_results(out)
    pd.testing.assert_frame_equal(_comparable(df), _comparable(expected.iloc[1:]))
    assert sorted(p.name for p in out.iterdir()) == before


def test_a_compaction_moves_an_unreadable_file_aside_and_merges_the_rest(reference, tmp_path):
    _, expected = reference
    out = tmp_path / "out"
    files = _one_file_per_trial(reference, out)
    files[-1].write_bytes(b"PAR1")
    # a file of the same name quarantined before (copied back by hand, still damaged)
    (out / QUARANTINE).mkdir()
    (out / QUARANTINE / files[-1].name).write_bytes(b"older")
    with pytest.warns(CorruptResultWarning, match="moved to"):
        merged = compact(out)
    assert _data_files(out) == [merged]
    assert (out / QUARANTINE / files[-1].name).read_bytes() == b"older"
    assert (out / QUARANTINE / f"{files[-1].name}.1").read_bytes() == b"PAR1"
    pd.testing.assert_frame_equal(_comparable(load_results(out)),
                                  _comparable(expected.iloc[:-1]))


def test_a_sweep_with_no_seeds_is_refused_naming_seeds(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP.format(seeds="[]"))
    message = r"^sweep.seeds must not be empty: give a count >= 1, a list of seeds, or"
    with pytest.raises(ConfigError, match=message) as e:
        load_sweep(f)
    assert isinstance(e.value, ValueError) and e.value.key == "sweep.seeds"
    with pytest.raises(ConfigError, match=message):
        SweepSpec(base=TrialConfig(task="hold"), seeds=[], out=tmp_path / "out")
    assert not (tmp_path / "s_results").exists()


def test_the_cli_refuses_a_sweep_with_no_seeds_in_one_line(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP.format(seeds="[]"))
    done = subprocess.run([sys.executable, "-m", "screwsim.cli", "sweep", str(f),
                           "--no-progress"], capture_output=True, text=True, timeout=60,
                          check=False)
    assert done.returncode == 2, done.stderr
    assert done.stderr.startswith("screwsim sweep: error: sweep.seeds must not be empty")
    assert done.stderr.count("\n") == 1 and not (tmp_path / "s_results").exists()
