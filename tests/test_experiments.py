"""Every experiment script runs in --fast mode and what it writes is sound: valid figures,
finite data for every member reported as solved, summaries whose verdict agrees with the
period they record, and nothing written outside the output folder."""

import json
import re
import runpy
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rotorjax

ROOT = Path(__file__).parent.parent
EXPERIMENTS = ROOT / "experiments"
# execute_notebooks.py is the documentation's notebook runner, not an experiment: it is
# tested with the notebooks (tests/test_notebooks.py).
SCRIPTS = sorted(
    p
    for p in EXPERIMENTS.glob("*.py")
    if not p.name.startswith("_") and p.stem != "execute_notebooks"
)
# Experiments comparing with ROSS (the `[ross]` extra): skipped without it.
NEEDS_ROSS = {"fe_ross_friction", "fe_flexible_rotor"}
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _check_npz(path):
    data = np.load(path, allow_pickle=False)
    if "success" in data:  # a sweep: failed members are NaN, solved ones finite
        success = np.asarray(data["success"], bool)
        assert success.any(), f"{path.name}: every member failed"
        assert np.all(np.isfinite(data["poincare"][success])), path.name
        assert np.all(np.isnan(data["poincare"][~success])), path.name
    else:  # one response
        for name in ("waveform", "poincare"):
            assert data[name].size and np.all(np.isfinite(data[name])), (path.name, name)
        assert float(data["delta"]) > 0 and float(data["speed"]) > 0, path.name


def _check_summary(path):
    record = json.loads(path.read_text())
    verdict, period = record["rotorjax"], record["period"]
    assert (
        (verdict == f"P{period}")
        if period > 0
        else verdict in ("chaotic", "quasiperiodic", "unresolved")
    ), (path.name, verdict, period)
    assert np.isfinite(record["exponent"]) and record["max_r_over_delta"] > 0, path.name
    if verdict == "chaotic":
        assert record["exponent"] > 0, (path.name, record["exponent"])
    # The figure and the data of the same case are there too, and the data has the period
    # the summary reports.
    assert path.with_suffix(".png").exists(), path.with_suffix(".png").name
    data = np.load(path.with_suffix(".npz"), allow_pickle=False)
    assert rotorjax.poincare_period(data["poincare"], float(data["delta"])) == period, path.name


def _tracked_changes():
    status = subprocess.run(
        ["git", "status", "--porcelain", "--", "docs", "experiments"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    return status.stdout if status.returncode == 0 else None


@pytest.mark.slow
@pytest.mark.parametrize("script", SCRIPTS, ids=[p.stem for p in SCRIPTS])
def test_experiment_runs_fast(script, tmp_path, monkeypatch):
    if script.stem in NEEDS_ROSS:
        pytest.importorskip("ross")
    before = _tracked_changes()
    monkeypatch.syspath_prepend(str(EXPERIMENTS))
    monkeypatch.setattr(sys, "argv", [str(script), "--fast", "--out", str(tmp_path)])
    runpy.run_path(str(script), run_name="__main__")
    # The sweep stores' chunk files are the sweep's own business (tests/test_sweep_store.py).
    written = sorted(
        p
        for p in tmp_path.rglob("*")
        if p.is_file()
        and not any(d.startswith("store") for d in p.relative_to(tmp_path).parts[:-1])
    )
    assert any(p.suffix in (".png", ".md") for p in written), [p.name for p in written]
    for path in written:
        if path.suffix == ".png":
            assert path.read_bytes()[:8] == PNG_SIGNATURE and path.stat().st_size > 5_000, path
        elif path.suffix == ".npz":
            _check_npz(path)
        elif path.suffix == ".json":
            _check_summary(path)
        elif path.suffix == ".md":
            text = path.read_text()
            assert text.count("\n|") >= 3 and not re.search(r"\bnan\b", text), path.name
    # --fast writes only to the output folder, never over the repository's docs.
    if before is not None:
        assert _tracked_changes() == before
