"""Figures of a response, in the layout of the paper's Figs. 3-13, and Fig. 14; bifurcation
diagrams and branches; the cascade of a speed sweep and the orbit plot (`rotorjax.plot._figures`);
an FE rotor's Campbell diagram and mode shapes (`rotorjax.plot._fe`).

Every function returns a matplotlib `Figure`; saving it is the caller's choice. Import
matplotlib's backend as you like before calling (the CLI uses Agg).
"""

import dataclasses
from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np

from .._analysis._orbit import Orbit
from .._analysis._spectrum import full_spectrum, spectrum
from .._integrate._solve import Response
from .._model._rigid import as_model as _as_model
from ._fe import campbell, mode_shape_figure
from ._figures import (
    LABELS,
    SPEED_UNITS,
    cascade_figure,
    gravity_figure,
    orbit_figure,
    speed_in,
    speed_label,
)
from ._figures import cell_edges as _cell_edges
from ._figures import stator_centre as _stator_centre

__all__ = [
    "bifurcation_figure",
    "branches_figure",
    "campbell",
    "cascade_figure",
    "gravity_figure",
    "mode_shape_figure",
    "orbit_figure",
    "redraw",
    "response_figure",
]

_MICRONS = 1e6


def response_figure(
    response: Response,
    *,
    coordinate: str = "r",
    max_order: float = 5.0,
    full: bool = False,
    classification: str | None = None,
    revolutions: int | None = 24,
    clearance: float | None = None,
):
    """The paper's four panels for one `Response`, or for a measured `Orbit`.

    An `Orbit` is drawn the same way (its waveform, orbit, spectrum and its Poincaré
    section at the keyphasor times, `Orbit.poincare`); the clearance circle is drawn only
    when `clearance=` (m) is given, and `revolutions` counts from the record's end.

    (a) waveform of r/delta (or ux/delta, uy/delta) over the kept revolutions with the
    contact threshold r/delta = 1; (b) orbit uy/delta against ux/delta with the clearance
    circle and the Poincaré points; (c) amplitude spectra of ux, uy (`spectrum`) against
    frequency in orders of the shaft speed, log scale, or with `full=True` the full
    spectrum (forward and backward whirl, `full_spectrum`); (d) the Poincaré section.

    **Arguments:**

    - `response`: a successful `Response` (a failed one raises `RuntimeError`).
    - `coordinate`: the waveform panel's quantity, "r", "ux" or "uy".
    - `max_order`: the spectrum's upper frequency in orders of n, > 0.
    - `full`: plot the full spectrum in panel (c).
    - `revolutions`: how many of the last kept revolutions panels (a) and (b) draw (None:
      all); the spectrum and the Poincaré points always use all of them.
    - `classification`: a verdict (e.g. from `rotorjax.classify`) to add to the title.

    **Returns:** the matplotlib `Figure`.
    """
    if isinstance(response, Orbit):
        return _orbit_figure(
            response, coordinate, max_order, full, classification, revolutions, clearance
        )
    response.check()
    if np.ndim(response.success) != 0:
        raise ValueError("response_figure: pass one Response, not a batch")
    if coordinate not in ("r", "ux", "uy"):
        raise ValueError(
            f"response_figure: coordinate must be 'r', 'ux' or 'uy', got {coordinate!r}"
        )
    if not max_order > 0:
        raise ValueError(f"response_figure: max_order must be > 0, got {max_order}")
    if revolutions is not None and not (isinstance(revolutions, int) and revolutions >= 1):
        raise ValueError(
            f"response_figure: revolutions must be None or an int >= 1, got {revolutions!r}"
        )
    delta = float(response.params.delta)
    shown = slice(None)
    if revolutions is not None:
        shown = slice(-revolutions * response.samples_per_revolution, None)
    time = np.asarray(response.tau[shown]) / (2 * np.pi)
    # Relative to the stator's centre (an FE rotor's offset or flexible stator).
    cx, cy = _stator_centre(response)
    ux = (np.asarray(response.ux) - cx)[shown] / delta
    uy = (np.asarray(response.uy) - cy)[shown] / delta
    keyed = slice(None, None, response.samples_per_revolution)
    px = (np.asarray(response.poincare[:, 0]) - cx[keyed][: len(response.poincare)]) / delta
    py = (np.asarray(response.poincare[:, 2]) - cy[keyed][: len(response.poincare)]) / delta
    ratio, zeta = float(response.speed_ratio), _as_model(response.params).damping_ratio
    zeta = "" if zeta is None else rf", $\zeta$ = {float(zeta):.4g}"
    title = rf"$n/\bar\omega_n$ = {ratio:.4g}{zeta}"
    panels = _Panels(coordinate, max_order, full, classification, title, circle=1.0, unit="δ")
    return _four_panels(response, _Traces(time, ux, uy, px, py), panels)


def _orbit_figure(orbit, coordinate, max_order, full, classification, revolutions, clearance):
    if coordinate not in ("r", "ux", "uy"):
        raise ValueError(
            f"response_figure: coordinate must be 'r', 'ux' or 'uy', got {coordinate!r}"
        )
    scale = float(clearance) if clearance is not None else 1e-6
    shown = slice(None)
    if revolutions is not None:
        shown = slice(-round(revolutions * orbit.samples_per_revolution), None)
    time = np.asarray(orbit.tau[shown]) / (2 * np.pi)
    ux = np.asarray(orbit.x[shown]) / scale
    uy = np.asarray(orbit.y[shown]) / scale
    poincare = np.asarray(orbit.poincare) / scale
    title = f"measured orbit, n = {float(orbit.speed):.6g} rad/s"
    panels = _Panels(
        coordinate,
        max_order,
        full,
        classification,
        title,
        circle=1.0 if clearance is not None else None,
        unit="δ" if clearance is not None else "μm",
    )
    traces = _Traces(time, ux, uy, poincare[:, 0], poincare[:, 1])
    return _four_panels(orbit, traces, panels)


@dataclasses.dataclass(frozen=True)
class _Panels:
    """How `response_figure` draws its four panels: the waveform's `coordinate`, the
    spectrum's `max_order` and `full`ness, the `classification` and `title`; `circle` the
    radius of the clearance circle (None: none), `unit` the displacement unit of the
    labels ("δ" for ratios to the clearance)."""

    coordinate: str
    max_order: float
    full: bool
    classification: str | None
    title: str
    circle: float | None
    unit: str


class _Traces(NamedTuple):
    """The drawn samples: revolutions `time`, displacements `ux`, `uy` and the Poincaré
    points `px`, `py`, in the labels' unit."""

    time: np.ndarray
    ux: np.ndarray
    uy: np.ndarray
    px: np.ndarray
    py: np.ndarray


def _four_panels(record, traces: _Traces, panels: _Panels):
    """The four panels of `record` (a `Response` or an `Orbit`)."""
    time, ux, uy, px, py = traces
    coordinate, max_order, full = panels.coordinate, panels.max_order, panels.full
    circle, unit, title = panels.circle, panels.unit, panels.title
    classification = panels.classification
    wave = {"r": np.hypot(ux, uy), "ux": ux, "uy": uy}[coordinate]
    over = r"$/\delta$ (–)" if unit == "δ" else f" ({unit})"

    fig, axes = plt.subplots(2, 2, figsize=(10, 8), layout="constrained")
    ax = axes[0, 0]
    ax.plot(time, wave, lw=0.8)
    if coordinate == "r" and circle is not None:
        ax.axhline(1.0, ls="--", color="k", lw=0.8, label=r"contact, $r/\delta = 1$")
        ax.legend(loc="lower right", fontsize="small")
    ax.set_xlabel(r"shaft revolutions, $nt/2\pi$ (–)")
    ax.set_ylabel({"r": "$r$", "ux": "$u_x$", "uy": "$u_y$"}[coordinate] + over)
    ax.set_title("(a) waveform")

    ax = axes[0, 1]
    theta = np.linspace(0, 2 * np.pi, 400)
    if circle is not None:
        ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1.5, label="clearance")
    ax.plot(ux, uy, lw=0.6, label="orbit")
    ax.plot(px, py, "o", color="C3", ms=4, label="Poincaré points")
    ax.set_aspect("equal")
    ax.set_xlabel("$u_x$" + over)
    ax.set_ylabel("$u_y$" + over)
    ax.set_title("(b) orbit")
    ax.legend(loc="upper right", fontsize="small")

    ax = axes[1, 0]
    peak = 0.0
    if full:
        s = full_spectrum(record)
        order = np.asarray(s.order)
        amplitude = np.asarray(s.amplitude) * _MICRONS
        sel = (order != 0) & (np.abs(order) <= max_order)
        ax.semilogy(order[sel], amplitude[sel], lw=0.8, color="C2", label=r"$u_x + i\,u_y$")
        ax.axvline(0.0, color="k", lw=0.5)
        ax.set_xlabel("frequency / shaft speed (orders; < 0: backward whirl)")
        ax.set_ylabel("whirl amplitude (μm)")
        ax.set_title("(c) full spectrum")
        peak = amplitude[sel].max(initial=0.0)
    else:
        s = spectrum(record)
        order = np.asarray(s.order)
        sel = (order > 0) & (order <= max_order)
        for values, label in ((s.ux, r"$u_x$"), (s.uy, r"$u_y$")):
            amplitude = np.asarray(values) * _MICRONS
            ax.semilogy(order[sel], amplitude[sel], lw=0.8, label=label)
            peak = max(peak, amplitude[sel].max(initial=0.0))
        ax.set_xlabel("frequency / shaft speed (orders)")
        ax.set_ylabel("amplitude (μm)")
        ax.set_title("(c) spectrum")
    if peak > 0:
        # Exactly periodic responses have leakage-free floors near 1e-20 m; show 8 decades.
        ax.set_ylim(peak * 1e-8, peak * 3)
    ax.legend(fontsize="small")

    ax = axes[1, 1]
    ax.plot(px, py, ".", color="C3", ms=3)
    ax.set_xlabel("$u_x$" + over)
    ax.set_ylabel("$u_y$" + over)
    ax.set_title("(d) Poincaré section")

    if classification is not None:
        title += f": {classification}"
    fig.suptitle(title)
    return fig


def branches_figure(branches, sweep=None, *, coordinate: str = "ux", ax=None):
    """Continued branches of periodic orbits over a brute-force bifurcation diagram.

    Each branch (and the branches switched onto from it, `Branch.children`) is drawn as its
    Poincaré points against the control parameter: solid where stable, dashed where
    unstable, with a marker at every located event (fold, period doubling, Neimark-Sacker,
    grazing).

    **Arguments:**

    - `branches`: a `rotorjax.Branch` or a sequence of them.
    - `sweep`: optional brute-force diagram to draw underneath, any object with `values`
      (B,), `poincare` (B, keep, 4) in m, `success` (B,) and `name` (e.g. a sweep result);
      its name must be the branches' control.
    - `coordinate`: "ux" or "uy", the Poincaré coordinate plotted (divided by delta).
    - `ax`: a matplotlib axes to draw into; None makes a new figure.

    **Returns:** the matplotlib `Figure`.
    """
    if coordinate not in ("ux", "uy"):
        raise ValueError(f"branches_figure: coordinate must be 'ux' or 'uy', got {coordinate!r}")
    if not isinstance(branches, (list, tuple)):
        branches = [branches]
    if not branches:
        raise ValueError("branches_figure: give at least one branch")
    index = {"ux": 0, "uy": 2}[coordinate]
    name = branches[0].name
    delta = float(branches[0].params.delta)
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 5), layout="constrained")
    else:
        fig = ax.figure
    if sweep is not None:
        if getattr(sweep, "name", name) != name:
            raise ValueError(
                f"branches_figure: the sweep varies {sweep.name!r}, the branches {name!r}"
            )
        values = np.asarray(sweep.values)
        points = np.asarray(sweep.poincare)[..., index] / delta
        ok = np.asarray(sweep.success)
        xs = np.repeat(values[ok], points.shape[1])
        ax.plot(xs, points[ok].ravel(), ",", color="0.5", label="simulation (Poincaré)")
    markers = {"fold": "s", "period_doubling": "o", "neimark_sacker": "D", "grazing": "^"}
    labelled = set()

    def draw(branch, colour_index):
        colour = f"C{colour_index % 10}"
        values = np.asarray(branch.values)
        points = np.asarray(branch.poincare)[..., index] / delta
        stable = np.asarray(branch.stable)
        for j in range(branch.period):
            for flag, style in ((True, "-"), (False, "--")):
                # Mask the other stability, keeping the joining point so segments meet.
                keep = stable == flag
                keep = keep | np.roll(keep, 1) & (np.arange(len(keep)) > 0)
                y = np.where(keep, points[:, j], np.nan)
                label = None
                if j == 0:
                    label = f"P{branch.period} {'stable' if flag else 'unstable'}"
                    label = None if label in labelled else label
                    labelled.add(label)
                ax.plot(values, y, style, color=colour, lw=1.5, label=label)
        for event in branch.events:
            state = np.asarray(event.state)[index] / delta
            label = event.kind.replace("_", " ")
            ax.plot(
                float(event.value),
                state,
                markers[event.kind],
                color="k",
                mfc="none",
                ms=7,
                label=None if label in labelled else label,
            )
            labelled.add(label)
        for child in branch.children:
            draw(child, colour_index + 1)

    for i, branch in enumerate(branches):
        draw(branch, 2 * i)
    ax.set_xlabel(name)
    ax.set_ylabel(rf"${coordinate[0]}_{coordinate[1]}/\delta$ at $\tau = 2\pi k$ (–)")
    ax.legend(fontsize="small")
    return fig


_CONTROL_LABELS = {
    "speed_ratio": r"shaft speed $n/\bar\omega_n$ (–)",
    "speed": r"shaft speed $n$ (rad/s)",
    "kxx/kyy": r"$k_{xx}/k_{yy}$ (–)",
    "kxy/kyy": r"$k_{xy}/k_{yy}$ (–)",
}


def bifurcation_figure(
    sweep, *, coordinate: str = "ux", ax=None, markersize: float = 1.0, speed_unit=None
):
    """Poincaré return points against the control value: the paper's Figs. 18-22.

    Each member contributes its `keep` return points $u_x/\\delta$ (or $u_y/\\delta$) at
    its control value. Failed members (`success=False`) have no points; they are marked
    with a red cross at the bottom of the axes, so a gap in the diagram is never mistaken
    for missing physics. In follow mode the upward and downward continuations are drawn
    in two colours, so coexisting attractors and hysteresis show.

    **Arguments:**

    - `sweep`: a `rotorjax.Sweep`.
    - `coordinate`: `"ux"` (Figs. 18-21) or `"uy"` (Fig. 22).
    - `ax`: a matplotlib `Axes` to draw into; default a new figure.
    - `markersize`: size of the return-point dots.
    - `speed_unit`: for a sweep of the speed, the axis unit: `"ratio"` ($n/\\bar\\omega_n$),
      `"rad/s"` or `"rpm"`; default the control's own.

    **Returns:** the matplotlib `Figure`.
    """
    if coordinate not in ("ux", "uy"):
        raise ValueError(f"bifurcation_figure: coordinate must be 'ux' or 'uy', got {coordinate!r}")
    column = 0 if coordinate == "ux" else 2
    values = np.asarray(sweep.values)
    xlabel = _CONTROL_LABELS.get(sweep.name, sweep.name)
    if speed_unit is not None:
        if sweep.name not in ("speed_ratio", "speed") or speed_unit not in SPEED_UNITS:
            raise ValueError(
                "bifurcation_figure: speed_unit ('ratio', 'rad/s' or 'rpm') is for sweeps of "
                f"the speed; got {speed_unit!r} for a sweep of {sweep.name!r}"
            )
        values = speed_in(speed_unit, sweep.speed, sweep.omega_bar)
        xlabel = speed_label(speed_unit)
    delta = np.asarray(sweep.params.delta)
    points = np.asarray(sweep.poincare[..., column]) / delta[:, None]
    ok = np.asarray(sweep.success)
    direction = np.asarray(sweep.direction)
    keep = points.shape[1]
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 5), layout="constrained")
    else:
        fig = ax.figure
    groups = [(direction == 0, "k", None)]
    if np.any(direction != 0):
        groups = [(direction > 0, "C0", "upward"), (direction < 0, "C1", "downward")]
    for select, color, label in groups:
        good = select & ok
        ax.plot(
            np.repeat(values[good], keep),
            points[good].ravel(),
            ".",
            color=color,
            ms=markersize,
            ls="none",
            label=label,
        )
    failed = ~ok
    if np.any(failed):
        ax.plot(
            values[failed],
            np.full(failed.sum(), 0.02),
            "x",
            color="C3",
            ms=5,
            transform=ax.get_xaxis_transform(),
            ls="none",
            label=f"failed ({int(failed.sum())})",
        )
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize="small", markerscale=4)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(LABELS[coordinate][:-4] + " (Poincaré return points)")
    ax.set_title(f"bifurcation diagram, last {keep} of {sweep.revolutions} revolutions")
    return fig


def _regime_colours():
    """One colour per `REGIMES` entry: periods 1-8 from a qualitative map (and yellow), grey for
    longer periods, blue quasiperiodic, red chaotic, light grey unresolved, white no
    contact, black failed."""
    from .._batch._maps import MAX_COLOURED_PERIOD

    periods = [plt.get_cmap("tab10")(i) for i in (2, 1, 4, 8, 6, 5, 9)] + ["#ffd92f"]
    periods = periods[:MAX_COLOURED_PERIOD]
    return periods + ["#7f7f7f", "#1f4fbf", "#d62728", "#d9d9d9", "#ffffff", "#000000"]


def regime_map(sweep, *, classification=None, axes=None):
    """A regime map of a two-parameter sweep: each member's verdict as a categorical
    colour (periods 1-8 each a colour, longer periods, quasiperiodic, chaotic, unresolved,
    no contact, failed), and beside it the largest Lyapunov exponent when the sweep has
    them (`sweep(..., lyapunov=True)`).

    **Arguments:**

    - `sweep`: a two-parameter `rotorjax.Sweep` (`sweep(params, {a: v1, b: v2}, ...)`); the
      first control is the horizontal axis.
    - `classification`: the verdicts to draw (default `sweep.classification`; e.g.
      `rotorjax.classify_sweep(sweep, period_tol=...)` for other tolerances).
    - `axes`: one or two matplotlib `Axes` to draw into; default a new figure.

    **Returns:** the matplotlib `Figure`.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm
    from matplotlib.patches import Patch

    from .._batch._maps import REGIMES, regime_codes

    if not isinstance(sweep.name, tuple) or len(sweep.shape) != 2:
        raise ValueError(
            "regime_map: the sweep must be a two-parameter grid "
            "(sweep(params, {a: v1, b: v2}, ...))"
        )
    labels = sweep.classification if classification is None else np.asarray(classification)
    codes = regime_codes(labels)
    exponents = sweep.lyapunov is not None
    if axes is None:
        count = 2 if exponents else 1
        fig, axes = plt.subplots(
            1, count, figsize=(6.5 * count, 5), layout="constrained", squeeze=False
        )
        axes = list(axes[0])
    else:
        axes = list(np.atleast_1d(axes))
        fig = axes[0].figure
    x, y = (np.asarray(v) for v in sweep.values)
    colours = _regime_colours()
    cmap = ListedColormap(colours)
    norm = BoundaryNorm(np.arange(len(REGIMES) + 1) - 0.5, len(REGIMES))
    ax = axes[0]
    ax.pcolormesh(_cell_edges(x), _cell_edges(y), codes.T, cmap=cmap, norm=norm, edgecolors="none")
    present = sorted(set(codes.ravel().tolist()))
    ax.legend(
        handles=[Patch(facecolor=colours[i], edgecolor="0.5", label=REGIMES[i]) for i in present],
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize="small",
        frameon=False,
    )
    xname, yname = sweep.name
    for a in axes:
        a.set_xlabel(_CONTROL_LABELS.get(xname, xname))
        a.set_ylabel(_CONTROL_LABELS.get(yname, yname))
    ax.set_title(f"regimes, last {sweep.poincare.shape[-2]} of {sweep.revolutions} revolutions")
    if exponents and len(axes) > 1:
        values = np.asarray(sweep.lyapunov)
        finite = values[np.isfinite(values)]
        span = max(float(np.abs(finite).max()) if finite.size else 1.0, 1e-3)
        mesh = axes[1].pcolormesh(
            _cell_edges(x),
            _cell_edges(y),
            values.T,
            cmap="RdBu_r",
            norm=TwoSlopeNorm(vcenter=0.0, vmin=-span, vmax=span),
            edgecolors="none",
        )
        fig.colorbar(mesh, ax=axes[1], label="largest Lyapunov exponent (1/revolution)")
        axes[1].set_title("largest Lyapunov exponent (NaN: failed, blank)")
    return fig


def basin_figure(basins, *, ax=None):
    """Basins of attraction (`rotorjax.basins`): each initial displacement coloured by the
    attractor it settles on, with each attractor's Poincaré points marked.

    **Arguments:**

    - `basins`: a `rotorjax.Basins`.
    - `ax`: a matplotlib `Axes`; default a new figure.

    **Returns:** the matplotlib `Figure`.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    from .._batch._maps import APERIODIC, FAILED

    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 5.5), layout="constrained")
    else:
        fig = ax.figure
    delta = float(np.asarray(basins.sweep.params.delta).ravel()[0])
    labels = np.asarray(basins.labels)
    count = len(basins.attractors)
    palette = [plt.get_cmap("tab10")(i % 10) for i in range(count)]
    colours = ["#000000", "#d9d9d9"] + palette  # FAILED, APERIODIC, attractors 0..
    cmap = ListedColormap(colours)
    norm = BoundaryNorm(np.arange(FAILED, count + 1) - 0.5, len(colours))
    ax.pcolormesh(
        _cell_edges(basins.ux / delta),
        _cell_edges(basins.uy / delta),
        labels.T,
        cmap=cmap,
        norm=norm,
        edgecolors="none",
    )
    handles = []
    for i, (points, k) in enumerate(zip(basins.attractors, basins.attractor_period)):
        share = float(np.mean(labels == i))
        ax.plot(
            points[:, 0] / delta,
            points[:, 2] / delta,
            "o",
            mfc=palette[i],
            mec="k",
            ms=7,
            ls="none",
        )
        handles.append(
            Patch(
                facecolor=palette[i],
                edgecolor="0.5",
                label=f"attractor {i}: P{k} ({100 * share:.0f}%)",
            )
        )
    for value, text, colour in ((APERIODIC, "aperiodic", colours[1]), (FAILED, "failed", "k")):
        if np.any(labels == value):
            handles.append(Patch(facecolor=colour, edgecolor="0.5", label=text))
    theta = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(theta), np.sin(theta), "k--", lw=0.8)
    ax.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(1.01, 1.0),
        fontsize="small",
        frameon=False,
    )
    ax.set_xlabel(r"initial $u_x/\delta$")
    ax.set_ylabel(r"initial $u_y/\delta$")
    ax.set_aspect("equal")
    speed = float(np.asarray(basins.sweep.speed_ratio).ravel()[0])
    ax.set_title(f"basins of attraction, n / ω̄ = {speed:.4g} (dots: Poincaré points)")
    return fig


def fit_figure(fit, *, revolutions: float | None = None):
    """A `Fit` against its record: measured and fitted orbits, waveforms and residuals.

    (a) the orbit in the stator's frame (measured less the fitted or given probe offset,
    and the fitted model) with the clearance circle; (b) the waveforms $x/\\delta$,
    $y/\\delta$ measured and fitted against shaft revolutions; (c) the residuals
    (measured - model) / delta of both probes' directions, with the rms misfit and the
    estimated probe noise; the title holds the fitted values and standard errors.

    **Arguments:**

    - `fit`: a `rotorjax.Fit` (a failed fit is drawn too; its title says so).
    - `revolutions`: the last revolutions panels (b) and (c) draw (None: all).

    **Returns:** the matplotlib `Figure`.
    """
    delta = float(fit.params.delta)
    offset = np.asarray(fit.probe_offset)
    measured = (np.asarray(fit.measured) - offset) / delta
    model = (np.asarray(fit.model) - offset) / delta
    t = np.asarray(fit.t)
    speed = float(fit.speed)
    rev = t * speed / (2 * np.pi)
    shown = slice(None) if revolutions is None else rev >= rev[-1] - revolutions
    fig = plt.figure(figsize=(13, 6), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1, 1.6))
    ax = fig.add_subplot(grid[:, 0])
    theta = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1.2, label="clearance")
    ax.plot(measured[:, 0], measured[:, 1], ".", ms=2, color="C0", label="measured")
    ax.plot(model[:, 0], model[:, 1], lw=0.7, color="C3", label="fitted model")
    ax.set_aspect("equal")
    ax.set_xlabel("x / δ (stator frame)")
    ax.set_ylabel("y / δ")
    ax.set_title("(a) orbit")
    ax.legend(loc="upper right", fontsize="small")
    ax = fig.add_subplot(grid[0, 1])
    for k, name in enumerate("xy"):
        ax.plot(rev[shown], measured[shown, k], ".", ms=2, color=f"C{k}", label=f"{name} measured")
        ax.plot(rev[shown], model[shown, k], lw=0.7, color=f"C{k + 2}", label=f"{name} fitted")
    ax.set_ylabel("displacement / δ")
    ax.set_title("(b) waveforms")
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    ax = fig.add_subplot(grid[1, 1], sharex=ax)
    residual = measured - model
    for k, name in enumerate("xy"):
        ax.plot(rev[shown], residual[shown, k], ".", ms=2, color=f"C{k}", label=name)
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set_xlabel("shaft revolutions, nt / 2π")
    ax.set_ylabel("(measured - model) / δ")
    ax.set_title(f"(c) residuals: rms {fit.rms:.3g} δ, probe noise estimated {fit.noise:.2g} δ")
    ax.legend(loc="upper right", fontsize="x-small")
    parts = []
    for name in fit.fit:
        err = np.asarray(fit.stderr[name])
        if name == "imbalance_phase":
            parts.append(f"phase = {float(fit.imbalance_phase):.4g} ± {float(err):.2g} rad")
        elif name == "probe_offset":
            o = offset * 1e6
            parts.append(
                f"offset = ({o[0]:.3g}, {o[1]:.3g}) ± ({err[0] * 1e6:.2g}, {err[1] * 1e6:.2g}) μm"
            )
        else:
            parts.append(f"{name} = {fit.value(name):.4g} ± {float(err):.2g}")
    verdict = "" if bool(fit.success) else "NOT a success: "
    fig.suptitle(verdict + ", ".join(parts), fontsize="small")
    return fig


def redraw(result, *, delta: float | None = None) -> dict:
    """The figures that fit a result, by name: what `rotorjax plot FILE` draws.

    - `Response`: `"response"` (the four panels) and `"orbit"`;
    - `Sweep`: a two-parameter grid: `"regime_map"` (`plot.regime_map`: the verdicts,
      and the exponents when it has them); one control: `"bifurcation_ux"`,
      `"bifurcation_uy"`, and `"cascade"` and `"cascade_map"` when it kept spectra;
    - `Basins`: `"basins"` (`plot.basin_figure`);
    - `Branch`: `"branches"`; `Fit`: `"orbit"` (measured and fitted);
    - `Orbit` (measured): `"orbit"`, given `delta`;
    - `PeriodicOrbit`: `"orbit"`, the orbit integrated over one period from its fixed
      point with its own contact law (a short solve).

    **Arguments:** `result`: a rotorjax result, e.g. from `rotorjax.load`; `delta`: the
    clearance (m) for a measured `Orbit`.

    **Returns:** a dict name -> matplotlib `Figure`.

    **Raises:** `TypeError` for a result with no figure.
    """
    from .._analysis._branch import Branch
    from .._analysis._orbit import Orbit
    from .._analysis._periodic import PeriodicOrbit
    from .._batch._maps import Basins
    from .._batch._sweep import Sweep
    from .._integrate._solve import Response, simulate

    if isinstance(result, Response):
        return {"response": response_figure(result), "orbit": orbit_figure(result)}
    if isinstance(result, Basins):
        return {"basins": basin_figure(result)}
    if isinstance(result, Sweep) and isinstance(result.name, tuple):
        return {"regime_map": regime_map(result)}
    if isinstance(result, Sweep):
        out = {f"bifurcation_{c}": bifurcation_figure(result, coordinate=c) for c in ("ux", "uy")}
        if getattr(result, "spectrum", None) is not None:
            out["cascade"] = cascade_figure(result)
            out["cascade_map"] = cascade_figure(result, style="map")
        return out
    if isinstance(result, Branch):
        return {"branches": branches_figure(result)}
    if isinstance(result, Orbit):
        return {"orbit": orbit_figure(result, delta=delta)}
    if isinstance(result, PeriodicOrbit):
        result.check()
        k = result.period
        # With the orbit's own contact law, which its period and state belong to.
        response = simulate(
            result.params,
            speed=result.speed,
            x0=result.state,
            revolutions=k,
            keep=k,
            contact=result.contact,
        )
        return {"orbit": orbit_figure(response)}
    if hasattr(result, "measured") and hasattr(result, "model"):
        return {"orbit": orbit_figure(result)}
    raise TypeError(f"rotorjax plot: no figure for a {type(result).__name__}")
