"""Every notebook executes, at the small sizes ROTORJAX_FAST=1 selects."""

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = Path(__file__).parent.parent
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.ipynb"))
EXECUTED = ROOT / "docs" / "notebooks_executed"
# Notebooks that need ROSS (the `[ross]` extra): skipped without it.
NEEDS_ROSS = {"09_flexible_rotor"}


def test_notebooks_are_stored_without_outputs():
    assert NOTEBOOKS, "no notebooks found"
    for path in NOTEBOOKS:
        nb = nbformat.read(path, as_version=4)
        for cell in nb.cells:
            if cell.cell_type == "code":
                assert not cell.outputs and cell.execution_count is None, path.name


def test_notebooks_use_only_the_public_api():
    """A notebook is what a user copies: its code reaches rotorjax through public names
    only (`rj.x`, `rj.plot.x`, `rj.presets.x`), never a private module or name."""
    private = re.compile(r"\b(?:rj|rotorjax)(?:\.\w+)*\._\w")
    found = [
        f"{path.name}: {line.strip()}"
        for path in NOTEBOOKS
        for cell in nbformat.read(path, as_version=4).cells
        if cell.cell_type == "code"
        for line in cell.source.splitlines()
        if private.search(line)
    ]
    assert found == []


def test_executed_copies_are_current():
    """The documentation renders each notebook from its executed copy
    (`experiments/execute_notebooks.py`): every notebook has one, with the notebook's own
    code cells (re-run the script after changing a notebook), every code cell executed in
    order, and figures among the outputs."""
    import sys

    sys.path.insert(0, str(ROOT))
    from mkdocs_hooks import executed_copy

    for path in NOTEBOOKS:
        copy = EXECUTED / path.name
        assert copy.exists(), f"{path.name} has no executed copy in docs/notebooks_executed/"
        assert executed_copy(path) is not None, (
            f"docs/notebooks_executed/{path.name} is stale: its code cells differ from "
            f"notebooks/{path.name}"
        )
        executed = nbformat.read(copy, as_version=4)
        counts = [
            c.execution_count for c in executed.cells if c.cell_type == "code" and c.source.strip()
        ]
        assert counts == list(range(1, len(counts) + 1)), (path.name, counts)
        images = [
            o
            for c in executed.cells
            if c.cell_type == "code"
            for o in c.outputs
            if "image/png" in o.get("data", {})
        ]
        assert images, f"{path.name}: the executed copy shows no figure"
        assert not any(
            o.get("output_type") == "error"
            for c in executed.cells
            if c.cell_type == "code"
            for o in c.outputs
        ), path.name
        assert executed.metadata["rotorjax"]["sizes"] in ("full", "fast (ROTORJAX_FAST=1)")


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_executes(path, monkeypatch, tmp_path):
    if path.stem in NEEDS_ROSS:
        pytest.importorskip("ross", reason=f"{path.name} needs ROSS (the [ross] extra)")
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
        cell.execution_count
        for cell in nb.cells
        if cell.cell_type == "code" and cell.source.strip()
    ]
    assert counts == list(range(1, len(counts) + 1)), (path.name, counts)


def _runner():
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "execute_notebooks", ROOT / "experiments" / "execute_notebooks.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_notebook_runner_refuses_an_unknown_name(capsys):
    assert _runner().main(["no_such_notebook"]) == 2
    assert "no notebook named no_such_notebook" in capsys.readouterr().err


@pytest.mark.slow
def test_notebook_runner_writes_an_executed_copy(tmp_path):
    """experiments/execute_notebooks.py, as the docs use it, at the test sizes and into a
    temporary folder: the copy has the notebook's cells, their outputs and its record."""
    import sys

    sys.path.insert(0, str(ROOT))
    from mkdocs_hooks import code_cells

    runner = _runner()
    assert runner.main(["01_quickstart", "--fast", "--out", str(tmp_path), "--timeout", "600"]) == 0
    copy = nbformat.read(tmp_path / "01_quickstart.ipynb", as_version=4)
    source = nbformat.read(ROOT / "notebooks" / "01_quickstart.ipynb", as_version=4)
    assert code_cells(copy) == code_cells(source)
    assert any(
        "image/png" in o.get("data", {})
        for c in copy.cells
        if c.cell_type == "code"
        for o in c.outputs
    )
    assert copy.metadata["rotorjax"]["sizes"] == "fast (ROTORJAX_FAST=1)"
    assert not list(tmp_path.glob("*.partial"))
