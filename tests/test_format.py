"""The formatter decides the layout: `ruff format --check` passes on the package, tests,
benchmarks and experiments, and no line opts out of it."""

import pathlib
import shutil
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
TREES = ("rotorjax", "tests", "benchmarks", "experiments")


def _ruff() -> list[str]:
    exe = shutil.which("ruff", path=str(pathlib.Path(sys.executable).parent))
    if exe is None:
        pytest.skip("ruff is not installed in this environment (pip install -e '.[test]')")
    return [exe]


def test_ruff_format_leaves_every_file_unchanged():
    out = subprocess.run(
        [*_ruff(), "format", "--check", *TREES], cwd=ROOT, capture_output=True, text=True
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_no_line_opts_out_of_the_formatter():
    marker = "fmt" + ":"  # spelt apart so that this file does not match itself
    hits = [
        f"{path.relative_to(ROOT)}:{i}"
        for tree in TREES
        for path in sorted((ROOT / tree).rglob("*.py"))
        for i, line in enumerate(path.read_text().splitlines(), 1)
        if f"# {marker}" in line
    ]
    assert hits == []
