"""Shared plumbing of the figure scripts: arguments, output folder, one paper case run.

Each script reproduces one group of the paper's figures. `--fast` runs at small sizes (for
CI); without it, at the paper's resolution (1500 revolutions for responses). Outputs go to
`experiments/out/<script>/` unless `--out` says otherwise.
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import rotorjax as rj  # noqa: E402
from rotorjax.plot import response_figure  # noqa: E402

HERE = Path(__file__).resolve().parent


def parse_args(script: str, description: str, argv=None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--fast", action="store_true", help="small sizes, for CI")
    parser.add_argument("--out", type=Path, default=HERE / "out" / Path(script).stem)
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    try:  # sweeps spread their members over one JAX device per core
        rj.use_cpu_cores()
    except RuntimeError:  # JAX already started (e.g. run in-process by the tests)
        pass
    return args


def sizes(fast: bool) -> dict:
    """Revolutions for a response: the paper's 1500 (with 96 kept), or a CI-sized run."""
    if fast:
        return dict(revolutions=200, keep=24, exponent_revolutions=60)
    return dict(revolutions=1500, keep=96, exponent_revolutions=500)


def run_case(case: rj.presets.PaperCase, fast: bool, *, samples_per_revolution: int = 128) -> dict:
    """Simulate one paper case, classify it, and return a summary (and the Response)."""
    size = sizes(fast)
    start = time.perf_counter()
    revolutions = min(case.revolutions, size["revolutions"])
    response = rj.simulate(
        case.params,
        case.speed_ratio,
        revolutions=revolutions,
        keep=size["keep"],
        samples_per_revolution=samples_per_revolution,
        x0=case.x0,
    ).check()
    period = rj.poincare_period(response.poincare, case.params.delta)
    estimate = rj.lyapunov(
        case.params,
        speed=response.speed,
        revolutions=size["exponent_revolutions"],
        transient=0,
        x0=response.final_state,
        tolerance_revolutions=min(100, size["exponent_revolutions"]),
    ).check()
    exponent = float(estimate)
    verdict = rj._analysis._classify.verdict(period, exponent, estimate.uncertainty)
    r_over_delta = np.asarray(response.r) / float(case.params.delta)
    return dict(
        figure=case.figure,
        description=case.description,
        speed_ratio=case.speed_ratio,
        paper=case.paper_response,
        rotorjax=verdict,
        period=int(period),
        exponent=float(exponent),
        stderr=float(estimate.stderr),
        tolerance_error=float(estimate.tolerance_error),
        uncertainty=float(estimate.uncertainty),
        exponent_revolutions=size["exponent_revolutions"],
        max_r_over_delta=float(r_over_delta.max()),
        contact_fraction=float(np.mean(r_over_delta > 1.0)),
        revolutions=revolutions,
        seconds=time.perf_counter() - start,
        response=response,
    )


def save_response(summary: dict, out: Path) -> None:
    """Write the case's four-panel PNG, its data (npz) and its summary (json)."""
    response = summary["response"]
    name = summary["figure"]
    fig = response_figure(response, classification=summary["rotorjax"])
    fig.savefig(out / f"{name}.png", dpi=110)
    plt.close(fig)
    np.savez(
        out / f"{name}.npz",
        tau=np.asarray(response.tau),
        waveform=np.asarray(response.waveform),
        poincare=np.asarray(response.poincare),
        speed=float(response.speed),
        delta=float(response.params.delta),
    )
    record = {k: v for k, v in summary.items() if k != "response"}
    (out / f"{name}.json").write_text(json.dumps(record, indent=2))
    print(
        f"{name:7s} paper: {record['paper'] or '-':14s} rotorjax: {record['rotorjax']:14s} "
        f"largest exponent {record['exponent']:+.3f}/rev, "
        f"max r/delta {record['max_r_over_delta']:.3f}"
        f"  ({record['seconds']:.1f} s)",
        flush=True,
    )


def orbit_grid(args, names: list[str], shape: tuple[int, int], title, filename: str) -> dict:
    """Run paper cases and draw their orbits side by side (the layout of Figs. 15 and 16):
    the clearance circle, the last 24 revolutions and the Poincaré points. `title(name,
    summary)` gives each panel's title. Returns the summaries by figure panel."""
    cases = rj.presets.paper_cases()
    rows, cols = shape
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.7 * rows), layout="constrained")
    theta = np.linspace(0, 2 * np.pi, 400)
    summaries = {}
    for ax, name in zip(axes.ravel(), names):
        summary = run_case(cases[name], args.fast)
        save_response(summary, args.out)
        summaries[name] = summary
        r = summary["response"]
        d = float(r.params.delta)
        tail = slice(-24 * r.samples_per_revolution, None)
        ax.plot(np.cos(theta), np.sin(theta), "k", lw=1.2)
        ax.plot(np.asarray(r.ux[tail]) / d, np.asarray(r.uy[tail]) / d, lw=0.5)
        ax.plot(r.poincare[:, 0] / d, r.poincare[:, 2] / d, ".", color="C3", ms=3)
        ax.set_title(title(name, summary), fontsize="small")
        ax.set_aspect("equal")
        ax.set_xlabel(r"$u_x/\delta$")
        ax.set_ylabel(r"$u_y/\delta$")
    fig.savefig(args.out / filename, dpi=110)
    plt.close(fig)
    return summaries


def run_figures(script: str, description: str, figures: list[str], argv=None) -> list[dict]:
    args = parse_args(script, description, argv)
    cases = rj.presets.paper_cases()
    summaries = []
    for name in figures:
        summary = run_case(cases[name], args.fast)
        save_response(summary, args.out)
        summaries.append(summary)
    print(f"wrote {len(figures)} figures to {args.out}")
    return summaries


def fast_from_env() -> bool:
    """Notebooks and CI select small sizes with ROTORJAX_FAST=1."""
    return os.environ.get("ROTORJAX_FAST", "0") not in ("", "0")


if __name__ == "__main__":  # pragma: no cover
    sys.exit("run one of the figure scripts, e.g. experiments/fig03_06_periodic.py")


def sweep_sizes(fast: bool, num: int) -> dict:
    """Control values and revolutions of a bifurcation diagram: the paper's 500-revolution
    runs (keeping 100 return points) at `num` values, or a CI-sized run."""
    if fast:
        return dict(num=8, revolutions=60, keep=10)
    return dict(num=num, revolutions=500, keep=100)


def run_sweep(args, label: str, params, name: str, values, *, coordinate="ux", title="", **kw):
    """One bifurcation diagram: sweep, write npz and PNG. The store under the output folder
    makes an interrupted full run resume where it stopped."""
    from rotorjax.plot import bifurcation_figure

    start = time.perf_counter()
    size = sweep_sizes(args.fast, len(values))
    result = rj.sweep(
        params,
        name,
        values,
        revolutions=size["revolutions"],
        keep=size["keep"],
        store=args.out
        / (f"store_{label}_{values[0]:g}-{values[-1]:g}x{len(values)}_{size['revolutions']}rev"),
        **kw,
    )
    seconds = time.perf_counter() - start
    np.savez(
        args.out / f"{label}.npz",
        values=np.asarray(result.values),
        poincare=np.asarray(result.poincare),
        success=np.asarray(result.success),
        num_steps=np.asarray(result.num_steps),
    )
    coordinates = (coordinate,) if isinstance(coordinate, str) else coordinate
    for c in coordinates:
        fig = bifurcation_figure(result, coordinate=c)
        fig.axes[0].set_title(title)
        fig.savefig(args.out / f"{label}_{c}.png", dpi=110)
        plt.close(fig)
    failed = int(np.sum(~np.asarray(result.success)))
    print(
        f"{label}: {len(values)} values x {size['revolutions']} revolutions in {seconds:.1f} s"
        f" ({failed} failed members)",
        flush=True,
    )
    return result
