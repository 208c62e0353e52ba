"""Execute the notebooks and keep the executed copies the documentation site renders.

The notebooks in `notebooks/` are stored without outputs (the test suite runs them at
small sizes); this script runs each one, at full size unless `--fast`, in a fresh kernel,
and writes the executed copy, outputs and figures included, to
`docs/notebooks_executed/<name>.ipynb`. `mkdocs_hooks.py` renders a notebook's page from
its executed copy when the copy's code cells are the notebook's own, and says on the page
when and at which sizes it was executed; a notebook changed since it was executed is
rendered from its cells alone, marked not executed. A test (`tests/test_notebooks.py`)
fails when an executed copy no longer matches its notebook.

    python experiments/execute_notebooks.py                 # every notebook, full size
    python experiments/execute_notebooks.py 04_asymmetry    # one (a name or a prefix)
    python experiments/execute_notebooks.py --fast          # the test sizes (ROTORJAX_FAST=1)
    python experiments/execute_notebooks.py --out DIR       # the copies elsewhere

A notebook that fails or runs past `--timeout` seconds in one cell is reported and its
previous executed copy is kept; the script then exits with status 1.
"""

import argparse
import datetime
import os
import sys
import time
from pathlib import Path

import nbformat
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError, CellTimeoutError

ROOT = Path(__file__).resolve().parents[1]
SOURCE = ROOT / "notebooks"
EXECUTED = ROOT / "docs" / "notebooks_executed"


def execute(
    path: Path, fast: bool, timeout: float, out: Path = EXECUTED
) -> tuple[bool, float, str]:
    """Run one notebook; write its executed copy. Returns (ok, seconds, message)."""
    import rotorjax

    notebook = nbformat.read(path, as_version=4)
    saved = {k: os.environ.get(k) for k in ("MPLBACKEND", "ROTORJAX_FAST")}
    os.environ.pop("MPLBACKEND", None)  # the kernel's inline backend shows the figures
    if fast:
        os.environ["ROTORJAX_FAST"] = "1"
    else:
        os.environ.pop("ROTORJAX_FAST", None)
    client = NotebookClient(
        notebook,
        timeout=timeout,
        kernel_name="python3",
        resources={"metadata": {"path": str(SOURCE)}},
    )
    start = time.perf_counter()
    try:
        client.execute()
    except (CellExecutionError, CellTimeoutError) as error:
        return False, time.perf_counter() - start, str(error).splitlines()[0][:200]
    finally:  # the kernel inherited them; this process keeps its own
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
    seconds = time.perf_counter() - start
    notebook.metadata["rotorjax"] = {
        "executed": datetime.date.today().isoformat(),
        "rotorjax_version": rotorjax.__version__,
        "sizes": "fast (ROTORJAX_FAST=1)" if fast else "full",
        "seconds": round(seconds, 1),
        "cpu_count": os.cpu_count(),
    }
    out.mkdir(parents=True, exist_ok=True)
    target = out / path.name
    partial = target.with_suffix(".ipynb.partial")
    nbformat.write(notebook, partial)
    partial.replace(target)  # atomic: an interrupted run keeps the previous copy
    return True, seconds, f"wrote {target}"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("names", nargs="*", help="notebooks to run (name or prefix); default all")
    parser.add_argument("--fast", action="store_true", help="the test sizes (ROTORJAX_FAST=1)")
    parser.add_argument(
        "--out",
        type=Path,
        default=EXECUTED,
        help="folder of the executed copies (default docs/notebooks_executed)",
    )
    parser.add_argument(
        "--timeout", type=float, default=3600.0, help="seconds one cell may run (default 3600)"
    )
    args = parser.parse_args(argv)
    paths = sorted(SOURCE.glob("*.ipynb"))
    if args.names:
        chosen = [p for p in paths if any(p.stem.startswith(n) for n in args.names)]
        unknown = [n for n in args.names if not any(p.stem.startswith(n) for p in paths)]
        if unknown:
            print(
                f"execute_notebooks: error: no notebook named {', '.join(unknown)}; have "
                f"{', '.join(p.stem for p in paths)}",
                file=sys.stderr,
            )
            return 2
        paths = chosen
    failed = 0
    for path in paths:
        ok, seconds, message = execute(path, args.fast, args.timeout, args.out)
        failed += not ok
        print(f"{path.stem}: {'ok' if ok else 'FAILED'} in {seconds:.0f} s: {message}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
