"""The notebooks run top to bottom (nbclient, a fresh kernel of this interpreter)."""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


@pytest.fixture
def kernel(tmp_path, monkeypatch):
    """A kernel spec for this very interpreter (not whatever 'python3' is on the PATH)."""
    spec = tmp_path / "jupyter" / "kernels" / "screwsim-test"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "screwsim tests", "language": "python"}))
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    # jupyter_core warns (DeprecationWarning) unless told to use the platformdirs layout
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    return "screwsim-test"


def _execute(name: str, kernel: str, cwd: Path, timeout: int) -> tuple[str, int]:
    """Run a notebook; (its printed text, how many PNG figures it showed)."""
    import nbclient
    import nbformat

    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        f"{name} is saved with outputs (save it clean)"
    client = nbclient.NotebookClient(nb, timeout=timeout, kernel_name=kernel,
                                     resources={"metadata": {"path": str(cwd)}})
    client.execute()  # raises CellExecutionError with the failing cell's traceback
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    pngs = sum("image/png" in o.get("data", {}) for o in outputs)
    return text, pngs


@pytest.mark.parametrize("name", ["02_thread_model.ipynb"])
def test_notebook_runs_without_errors(name, kernel, tmp_path):
    text, pngs = _execute(name, kernel, tmp_path, timeout=120)
    assert "largest relative difference, model vs classical" in text
    assert pngs == 4


def _block(text: str, header: str) -> list[str]:
    """The lines printed after the line ``header``, up to the next empty line."""
    lines = text.splitlines()
    i = lines.index(header)
    out = []
    for line in lines[i + 1:]:
        if not line.strip():
            break
        out.append(line)
    return out


def test_the_tour_notebook_fastens_the_screw_stage_by_stage(kernel, tmp_path):
    text, pngs = _execute("01_tour.ipynb", kernel, tmp_path, timeout=300)
    assert "outcome: success, seated" in text
    # the stage summary: every stage of the job, in order, each starting where one ended
    rows = [line.split() for line in _block(text, "stages:")[2:]]
    assert [r[0] for r in rows] == ["tare", "touchdown", "search", "insertion", "seating",
                                    "run-down", "tightening"]
    starts, ends = [float(r[2]) for r in rows], [float(r[3]) for r in rows]
    assert starts[0] == 0.0 and all(abs(a - b) < 0.011 for a, b in zip(ends, starts[1:]))
    assert int(rows[5][1]) > 10  # the run-down: strokes and their ratchets
    # the second trial started off the head: touch probes found it, then the search the slot
    assert re.search(r"mount, seed 4, 10 mm: inserted, [1-9]\d* touch probes, found at "
                     r"'pass \d' after \d passes", text)
    torque = float(re.search(r"final torque (\d+\.\d+) N m, clamp force", text.split(
        "snug after")[1]).group(1))
    assert 0.5 <= torque < 0.55
    assert pngs == 4  # the timeline, two mounting figures, the driving figure


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    p, d = k / n, 1 + z * z / n
    c, h = (p + z * z / (2 * n)) / d, z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, c - h), min(1.0, c + h)


def test_the_sweep_notebook_tabulates_success_rates_with_wilson_intervals(kernel, tmp_path):
    text, pngs = _execute("03_sweep.ipynb", kernel, tmp_path, timeout=300)
    assert "ran 24, skipped 0, errors 0" in text
    assert "resumed: ran 0, skipped 24" in text
    block = _block(text, "success rate against protocol.estimate_error (Wilson 95 % intervals):")
    assert block[0].split()[:6] == ["estimate_error_mm", "trials", "successes", "rate",
                                    "ci_low", "ci_high"]
    rows = [[float(x) for x in line.split()[:6]] for line in block[1:]]
    assert [r[0] for r in rows] == [1.0, 3.0, 5.0, 7.0]
    for err, n, k, rate, lo, hi in rows:
        assert n == 6 and 0 <= k <= n and rate == pytest.approx(k / n, abs=5e-4)
        assert (lo, hi) == pytest.approx(_wilson(int(k), int(n)), abs=5e-4)
        assert lo <= rate <= hi
    assert rows[0][2] == 6  # the paper's protocol (a 1 mm disc): every trial mounts
    assert pngs == 1


FACTOR_NAMES = ("noise", "bias", "latency", "estimate_error", "friction")


def test_the_robustness_notebook_runs_a_small_study_and_tables_it(kernel, tmp_path, monkeypatch):
    monkeypatch.delenv("SCREWSIM_ROBUSTNESS_DATA", raising=False)  # the small live study
    text, pngs = _execute("04_robustness.ipynb", kernel, tmp_path, timeout=300)
    assert "the full design: 22 points, 20 distinct configs, 2000 trials at 100 seeds" in text
    assert "4 point(s) x 2 seed(s) of task 'fasten' on 2 process(es)" in text
    assert re.search(r"^ran 8 trials \(0 already done, 0 raised\)", text, re.M)
    # the report: its header, then one line per point of the latency sweep, 2 trials each
    lines = text.splitlines()
    i = next(i for i, line in enumerate(lines) if line.startswith("factor "))
    assert lines[i].split() == ["factor", "value", "n", "success", "95", "%", "CI", "failures"]
    rows = [line.split() for line in lines[i + 1:i + 5]]
    assert lines[i + 5].split()[0] not in FACTOR_NAMES + ("all", "base")  # no fifth point
    assert [r[0] for r in rows] == ["latency"] * 4
    assert [(r[1], r[2]) for r in rows] == [("0", "ms"), ("2", "ms"), ("5", "ms"), ("10", "ms")]
    assert all(r[3] == "2" for r in rows)
    assert lines[i + 3].endswith("target point (a test needs >= 100 trials)")  # 5 ms
    assert "4 rows, 8 trials in all" in text
    assert "resumed: ran 0, skipped 8 of 8" in text
    assert "an observed 95 % needs n >= 140 (133/140" in text
    assert pngs >= 1
