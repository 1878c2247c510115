"""The notebooks run top to bottom (nbclient, a fresh kernel of this interpreter)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[2] / "notebooks"


@pytest.mark.parametrize("name", ["02_thread_model.ipynb"])
def test_notebook_runs_without_errors(name, tmp_path, monkeypatch):
    import nbclient
    import nbformat

    # jupyter_core warns (DeprecationWarning) unless told to use the platformdirs layout
    monkeypatch.setenv("JUPYTER_PLATFORM_DIRS", "1")
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                                     resources={"metadata": {"path": str(tmp_path)}})
    client.execute()  # raises CellExecutionError with the failing cell's traceback
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "largest relative difference, model vs classical" in text
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 4
    assert os.path.exists(NOTEBOOKS / name)
