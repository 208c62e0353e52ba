r"""Figures of many members against their controls: the bifurcation diagram (Figs. 18-22),
continued branches over it, the cascade of a speed sweep, the regime map of a grid and
the basins of attraction.

Every figure takes the result object (a `Sweep`, a `Branch`, `Basins`), so it draws the
same from a result in memory and from one read back by `rotorjax.load`.
"""

import math
from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np

from ._units import (
    CONTROL_LABELS,
    FREQUENCY_UNITS,
    LABELS,
    MICRONS,
    SPEED_UNITS,
    cell_edges,
    check_unit,
    frequency_in,
    frequency_label,
    speed_in,
    speed_label,
)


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
    xlabel = CONTROL_LABELS.get(sweep.name, sweep.name)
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


def cascade_figure(
    sweep,
    *,
    style: str = "waterfall",
    frequency_unit: str = "order",
    speed_unit: str = "ratio",
    max_order: float = 3.0,
    orders=(-1.0, -0.5, 0.5, 1.0, 2.0),
    decades: float = 4.0,
    ax=None,
):
    r"""Cascade of a speed sweep: full-spectrum whirl amplitude against frequency and speed.

    Each member's full spectrum (forward whirl at positive, backward whirl at negative
    frequencies; `rotorjax.full_spectrum` of $u_x + i u_y$ over its kept revolutions) is
    drawn at its shaft speed. `style="waterfall"`: one trace per member, offset to its
    speed, heights in decades above the floor; `style="map"`: a colour map of
    $\log_{10}$ amplitude over frequency and speed. Dashed guides mark the whirl orders
    `orders` (vertical lines in orders, rays from the origin in Hz or cpm), so that a
    subharmonic such as the half-order line of a period-2 response is read off at once.

    **Arguments:**

    - `sweep`: a `rotorjax.Sweep` computed with `spectra=True` (its `order` and
      `spectrum` fields), over the speed (`"speed_ratio"` or `"speed"`) or any control.
    - `style`: `"waterfall"` or `"map"`.
    - `frequency_unit`: `"order"`, `"Hz"` or `"cpm"`; `speed_unit`: `"ratio"`
      ($n/\bar\omega_n$), `"rad/s"` or `"rpm"`.
    - `max_order`: the frequency range shown, $|\nu| \le$ `max_order` orders.
    - `orders`: whirl orders marked by guides (empty for none).
    - `decades`: the amplitude range drawn below the largest amplitude.
    - `ax`: a matplotlib `Axes` to draw into; default a new figure.

    **Returns:** the matplotlib `Figure`.
    """
    caller = "cascade_figure"
    _check_cascade(caller, sweep, style, frequency_unit, speed_unit, max_order, decades)
    cascade = _cascade_data(caller, sweep, speed_unit, max_order, decades)
    if ax is None:
        fig, ax = plt.subplots(figsize=(8, 6), layout="constrained")
    else:
        fig = ax.figure
    if style == "map":
        _cascade_map(fig, ax, cascade, frequency_unit)
    else:
        _cascade_waterfall(ax, cascade, frequency_unit, speed_unit, decades)
    _order_guides(ax, cascade, orders, max_order, frequency_unit)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel(frequency_label(frequency_unit))
    ax.set_ylabel(speed_label(speed_unit))
    kept = np.shape(sweep.poincare)[-2]
    ax.set_title(f"cascade: full spectrum of the last {kept} revolutions")
    return fig


def _check_cascade(caller, sweep, style, frequency_unit, speed_unit, max_order, decades):
    if style not in ("waterfall", "map"):
        raise ValueError(f"{caller}: style must be 'waterfall' or 'map', got {style!r}")
    check_unit(caller, "frequency_unit", frequency_unit, FREQUENCY_UNITS)
    check_unit(caller, "speed_unit", speed_unit, SPEED_UNITS)
    if getattr(sweep, "spectrum", None) is None:
        raise ValueError(
            f"{caller}: the sweep holds no spectra; run rotorjax.sweep(..., spectra=True)"
        )
    if not max_order > 0 or not decades > 0:
        raise ValueError(f"{caller}: max_order and decades must be > 0")


class _Cascade(NamedTuple):
    """What a cascade draws: the orders shown, each member's log amplitude (μm) clipped
    at `floor`, the speeds (rad/s) and their axis values `y`, and the members drawn."""

    order: np.ndarray
    logs: np.ndarray
    speed: np.ndarray
    y: np.ndarray
    members: np.ndarray
    floor: float
    peak: float


def _cascade_data(caller, sweep, speed_unit, max_order, decades) -> _Cascade:
    order = np.asarray(sweep.order)
    amplitude = np.asarray(sweep.spectrum) * MICRONS
    ok = np.asarray(sweep.success)
    speed = np.asarray(sweep.speed)
    y = speed_in(speed_unit, speed, sweep.omega_bar)
    shown = (np.abs(order) <= max_order) & (order != 0)
    order, amplitude = order[shown], amplitude[:, shown]
    direction = np.asarray(sweep.direction)
    # Members in speed order (a follow sweep holds each speed twice; draw the upward one).
    members = np.flatnonzero(ok & (direction >= 0))
    members = members[np.argsort(y[members], kind="stable")]
    if members.size == 0:
        raise ValueError(f"{caller}: no successful member to draw")
    peak = float(np.max(amplitude[members]))
    floor = peak * 10.0 ** (-decades)
    logs = np.log10(np.clip(amplitude, floor, None))
    return _Cascade(order, logs, speed, y, members, floor, peak)


def _cascade_map(fig, ax, c: _Cascade, frequency_unit) -> None:
    # Quadrilateral cells: x edges per member (Hz and cpm scale with speed), y edges
    # half-way between neighbouring speeds.
    ys = c.y[c.members]
    if ys.size == 1:
        edges = np.array([ys[0] * 0.99, ys[0] * 1.01])
    else:
        mid = 0.5 * (ys[1:] + ys[:-1])
        edges = np.concatenate([[2 * ys[0] - mid[0]], mid, [2 * ys[-1] - mid[-1]]])
    order = c.order
    d = np.diff(order).min(initial=1.0) if order.size > 1 else 1.0
    order_edges = np.concatenate([order - 0.5 * d, [order[-1] + 0.5 * d]])
    speeds = c.speed[c.members]
    speed_edges = np.interp(edges, ys, speeds) if ys.size > 1 else speeds[[0, 0]]
    x = frequency_in(frequency_unit, order_edges[None, :], speed_edges[:, None])
    yy = np.broadcast_to(edges[:, None], x.shape)
    mesh = ax.pcolormesh(
        x,
        yy,
        c.logs[c.members],
        shading="flat",
        cmap="viridis",
        vmin=math.log10(c.floor),
        vmax=math.log10(c.peak),
    )
    fig.colorbar(mesh, ax=ax, label=r"$\log_{10}$ whirl amplitude (μm)")


def _cascade_waterfall(ax, c: _Cascade, frequency_unit, speed_unit, decades) -> None:
    ys = c.y[c.members]
    spacing = np.min(np.diff(ys)) if ys.size > 1 else 1.0
    height = 2.5 * spacing / decades  # a trace rises `decades` x this over its floor
    for rank, m in enumerate(c.members):
        x = frequency_in(frequency_unit, c.order, c.speed[m])
        base = c.y[m]
        trace = base + height * (c.logs[m] - math.log10(c.floor))
        # Front (low speed) traces hide what rises behind them, as on a cascade plot.
        z = 3.0 - rank / (2.0 * c.members.size)
        ax.fill_between(x, base, trace, color="white", zorder=z, lw=0)
        ax.plot(x, trace, color="C0", lw=0.7, zorder=z)
    unit = {"ratio": "", "rad/s": " rad/s", "rpm": " rpm"}[speed_unit]
    ax.text(
        0.99,
        0.01,
        f"trace height: {decades:g} decades of amplitude = {2.5 * spacing:.3g}{unit} of speed axis",
        transform=ax.transAxes,
        ha="right",
        va="bottom",
        fontsize="small",
    )


def _order_guides(ax, c: _Cascade, orders, max_order, frequency_unit) -> None:
    """Dashed guides at the whirl `orders`: vertical lines in orders, rays from the origin
    in Hz or cpm; the speed axis starts just below the lowest member."""
    low, top = c.y[c.members].min(), c.y[c.members].max()
    per_speed = top / c.speed[c.members][np.argmax(c.y[c.members])]  # axis units per rad/s
    for nu in orders:
        if abs(nu) > max_order:
            continue
        if frequency_unit == "order":
            xs, line_y = np.array([nu, nu]), np.array([low, top])
        else:  # a ray from the origin: frequency = nu * n
            line_y = np.array([0.0, top])
            xs = frequency_in(frequency_unit, nu, line_y / per_speed)
        ax.plot(xs, line_y, ls="--", lw=0.8, color="C3", zorder=10)
        ax.annotate(
            f"{nu:g}×",
            (xs[-1], top),
            textcoords="offset points",
            xytext=(0, 3),
            ha="center",
            fontsize="small",
            color="C3",
        )
    ax.set_ylim(low - 0.05 * (top - low + 1e-12), None)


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
    ax.pcolormesh(cell_edges(x), cell_edges(y), codes.T, cmap=cmap, norm=norm, edgecolors="none")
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
        a.set_xlabel(CONTROL_LABELS.get(xname, xname))
        a.set_ylabel(CONTROL_LABELS.get(yname, yname))
    ax.set_title(f"regimes, last {sweep.poincare.shape[-2]} of {sweep.revolutions} revolutions")
    if exponents and len(axes) > 1:
        values = np.asarray(sweep.lyapunov)
        finite = values[np.isfinite(values)]
        span = max(float(np.abs(finite).max()) if finite.size else 1.0, 1e-3)
        mesh = axes[1].pcolormesh(
            cell_edges(x),
            cell_edges(y),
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
        cell_edges(basins.ux / delta),
        cell_edges(basins.uy / delta),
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
