"""The notebooks run top to bottom (nbclient, a fresh kernel of this interpreter)."""

from __future__ import annotations

import json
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


@pytest.mark.parametrize("name", ["02_thread_model.ipynb"])
def test_notebook_runs_without_errors(name, kernel, tmp_path):
    import nbclient
    import nbformat

    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=120, kernel_name=kernel,
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError with the failing cell's traceback
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "largest relative difference, model vs classical" in text
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 4
