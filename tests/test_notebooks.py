"""Every notebook executes, at the small sizes ROTORJAX_FAST=1 selects."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).parent.parent / "notebooks").glob("*.ipynb"))


def test_notebooks_are_stored_without_outputs():
    assert NOTEBOOKS, "no notebooks found"
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert not cell.outputs and cell.execution_count is None, path.name


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, monkeypatch, tmp_path):
    monkeypatch.setenv("ROTORJAX_FAST", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(path, as_version=4)
    client = NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    # Raises CellExecutionError, naming the cell, at the first cell that fails.
    client.execute()
    # And every non-empty code cell ran (none skipped), in order.
    counts = [
        cell.execution_count for cell in nb.cells
        if cell.cell_type == "code" and cell.source.strip()
    ]  # fmt: skip
    assert counts == list(range(1, len(counts) + 1)), (path.name, counts)
