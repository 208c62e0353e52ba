r"""Figures of one record: a simulated `Response`, a measured `Orbit`, a `Fit` against its
record: the paper's four panels (Figs. 3-13), the orbit plot, the fit's residuals.

Every figure takes the result object, so it draws the same from a result in memory and
from one read back by `rotorjax.load`.
"""

import dataclasses
import math
from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np

from .._analysis._orbit import Orbit
from .._analysis._spectrum import full_spectrum, spectrum
from .._integrate._solve import Response
from .._model._rigid import as_model
from ._units import LABELS, MICRONS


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
    ratio, zeta = float(response.speed_ratio), as_model(response.params).damping_ratio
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
        amplitude = np.asarray(s.amplitude) * MICRONS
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
            amplitude = np.asarray(values) * MICRONS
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


def _keyphasor_points(t, x, y, speed):
    """Positions at the keyphasor pulses $t_k = 2\\pi k / n$ within the record."""
    period = 2.0 * math.pi / speed
    first, last = math.ceil(t[0] / period - 1e-9), math.floor(t[-1] / period + 1e-9)
    tk = period * np.arange(first, last + 1)
    return np.interp(tk, t, x), np.interp(tk, t, y)


def _contact_arcs(x, y, pad: float = math.radians(2.0)):
    """The arcs of the stator rubbed: for each contact episode (consecutive samples with
    r > 1 in clearance units) the angles it spans, widened by `pad` each side so that a
    one-sample touch still shows. Returns the arcs' x and y, NaN between arcs, and the
    contact mask."""
    rubbing = np.hypot(x, y) > 1.0
    theta = np.unwrap(np.arctan2(y, x))
    edges = np.flatnonzero(np.diff(np.concatenate([[0], rubbing.astype(int), [0]])))
    arc_x, arc_y = [], []
    for start, stop in zip(edges[::2], edges[1::2], strict=True):
        lo, hi = theta[start:stop].min() - pad, theta[start:stop].max() + pad
        angles = np.linspace(lo, hi, max(8, int((hi - lo) / math.radians(1.0))))
        arc_x += [*np.cos(angles), np.nan]
        arc_y += [*np.sin(angles), np.nan]
    return np.asarray(arc_x), np.asarray(arc_y), rubbing


def orbit_figure(
    result,
    *,
    delta: float | None = None,
    revolutions: int | None = None,
    keyphasor: bool = True,
    contact: bool = True,
    ax=None,
):
    r"""The orbit plot: rotor centre in clearance units, the clearance circle, the rubbed
    arcs of the stator, and a keyphasor dot once per revolution.

    The keyphasor fires at $\tau = nt = 2\pi k$ (the imbalance at angle 0), so the dots of
    a simulated response are its Poincaré points, and for a measured orbit the positions
    at $t_k = 2\pi k/n$ (interpolated); a period-$k$ orbit shows $k$ dots. Samples with
    $r > \delta$ are drawn thick in red on the orbit, and their directions as thick arcs
    on the clearance circle: where on the stator the rotor rubbed.

    **Arguments:**

    - `result`: a `Response` (simulated), an `Orbit` (measured; give `delta`), or a `Fit`
      (its measured and fitted model orbits).
    - `delta`: the clearance (m) for an `Orbit`; default the result's own
      `params.delta`.
    - `revolutions`: the last revolutions drawn; default all.
    - `keyphasor`, `contact`: draw the keyphasor dots, the contact marks.
    - `ax`: a matplotlib `Axes`; default a new figure.

    **Returns:** the matplotlib `Figure`.
    """
    caller = "orbit_figure"
    if revolutions is not None and not (isinstance(revolutions, int) and revolutions >= 1):
        raise ValueError(f"{caller}: revolutions must be None or an int >= 1, got {revolutions!r}")
    traces = _orbit_traces(result, delta, caller)
    if ax is None:
        fig, ax = plt.subplots(figsize=(6, 6), layout="constrained")
    else:
        fig = ax.figure
    theta = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1.2, label="clearance")
    for i, (label, t, x, y, speed, style, dots) in enumerate(traces):
        if revolutions is not None and speed is not None:
            shown = min(revolutions, math.ceil((t[-1] - t[0]) * speed / (2.0 * math.pi) - 1e-9))
            start = t[-1] - shown * 2.0 * math.pi / speed
            sel = t > start
            t, x, y = t[sel], x[sel], y[sel]
            dots = None if dots is None else dots[-shown:]
        colour = f"C{i}"
        ax.plot(x, y, style, lw=0.7, ms=2, color=colour, label=label)
        if contact:
            arc_x, arc_y, rubbing = _contact_arcs(x, y)
            if np.any(rubbing):
                ax.plot(
                    x[rubbing],
                    y[rubbing],
                    "o",
                    ms=2.5,
                    color="C3",
                    label="in contact" if i == 0 else None,
                )
                ax.plot(
                    1.04 * arc_x,
                    1.04 * arc_y,
                    lw=4.0,
                    color="C3",
                    alpha=0.6,
                    solid_capstyle="butt",
                    label="rubbed arc" if i == 0 else None,
                )
        if keyphasor and (speed is not None or dots is not None):
            kx, ky = _keyphasor_points(t, x, y, speed) if dots is None else dots.T
            ax.plot(
                kx,
                ky,
                "o",
                color="k",
                mfc=colour,
                ms=6,
                zorder=5,
                label="keyphasor" if i == 0 else None,
            )
    ax.set_aspect("equal")
    ax.set_xlabel(LABELS["ux"])
    ax.set_ylabel(LABELS["uy"])
    ax.legend(loc="upper right", fontsize="small")
    ax.set_title("orbit")
    return fig


def _stator_centre(response):
    """The stator's centre (m) at each sample of a `Response` whose model observes its rub
    node, as (x, y) arrays of the waveform's length: the rub node's displacement minus the
    contact's (`contact_output`): an `FERotor`'s offset plus its flexible stator's motion.
    (0, 0) for the paper's rotor and where the response keeps no states."""
    model, states = as_model(response.params), response.states
    zero = np.zeros(np.shape(response.waveform)[:-1])
    if states is None or not model.observes_rub:
        return zero, zero
    centre = np.asarray(model.rub_output(states)) - np.asarray(model.contact_output(states))
    return centre[:, 0], centre[:, 2]


def _orbit_traces(result, delta, caller):
    """`(label, t, x/delta, y/delta, speed, style, keyphasor points or None)` for each
    orbit the result holds."""
    from .._analysis._orbit import Orbit
    from .._integrate._solve import Response

    if isinstance(result, Response):
        result.check()
        if np.ndim(result.success) != 0:
            raise ValueError(f"{caller}: pass one Response, not a batch")
        d = float(result.params.delta) if delta is None else float(delta)
        t, speed = np.asarray(result.t), float(result.speed)
        # Relative to the stator's centre (an FE rotor's offset or flexible stator).
        cx, cy = _stator_centre(result)
        ux, uy = (np.asarray(result.ux) - cx) / d, (np.asarray(result.uy) - cy) / d
        # The keyphasor fires at tau = 2 pi k: the Poincaré points, step ends of the solve
        # and every revolution's first sample.
        keyed = slice(None, None, result.samples_per_revolution)
        dots = np.asarray(result.poincare)[:, [0, 2]]
        dots = (dots - np.stack([cx[keyed], cy[keyed]], axis=-1)[: len(dots)]) / d
        return [("orbit", t, ux, uy, speed, "-", dots)]
    if isinstance(result, Orbit):
        if delta is None:
            raise ValueError(f"{caller}: a measured Orbit needs delta= (the clearance, m)")
        d, t, speed = float(delta), np.asarray(result.t), float(result.speed)
        return [
            ("measured", t, np.asarray(result.x) / d, np.asarray(result.y) / d, speed, "-", None)
        ]
    if hasattr(result, "measured") and hasattr(result, "model"):  # a Fit
        d = float(result.params.delta) if delta is None else float(delta)
        t = np.asarray(result.t)
        speed = _fit_speed(result)
        measured, model = np.asarray(result.measured) / d, np.asarray(result.model) / d
        return [
            ("measured", t, measured[:, 0], measured[:, 1], speed, ".", None),
            ("fitted model", t, model[:, 0], model[:, 1], speed, "-", None),
        ]
    raise TypeError(
        f"{caller}: expected a Response, an Orbit or a Fit, got {type(result).__name__}"
    )


def _fit_speed(fit) -> float | None:
    """The Fit's shaft speed (rad/s) where it records one (no keyphasor dots otherwise)."""
    return None if fit.speed is None else float(fit.speed)


def fit_figure(fit, *, revolutions: float | None = None):
    """A `Fit` against its record: measured and fitted orbits, waveforms and residuals.

    (a) the orbit in the stator's frame (measured less the fitted or given probe offset,
    and the fitted model) with the clearance circle; (b) the waveforms $x/\\delta$,
    $y/\\delta$ measured and fitted against shaft revolutions; (c) the residuals
    (measured - model) / delta of both probes' directions, with the rms misfit and the
    estimated probe noise; the title holds the fitted values and standard errors. A record
    of several probe pairs draws each pair in each panel, numbered in the record's order.

    **Arguments:**

    - `fit`: a `rotorjax.Fit` (a failed fit is drawn too; its title says so).
    - `revolutions`: the last revolutions panels (b) and (c) draw (None: all).

    **Returns:** the matplotlib `Figure`.
    """
    delta = float(fit.params.delta)
    offset = np.asarray(fit.probe_offset)
    pairs = np.shape(fit.measured)[1] // 2
    shift = np.tile(offset, pairs)  # every pair reads the stator centre alike
    measured = (np.asarray(fit.measured) - shift) / delta
    model = (np.asarray(fit.model) - shift) / delta
    t = np.asarray(fit.t)
    speed = float(fit.speed)
    rev = t * speed / (2 * np.pi)
    shown = slice(None) if revolutions is None else rev >= rev[-1] - revolutions
    fig = plt.figure(figsize=(13, 6), layout="constrained")
    grid = fig.add_gridspec(2, 2, width_ratios=(1, 1.6))
    ax = fig.add_subplot(grid[:, 0])
    theta = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1.2, label="clearance")

    def named(label, pair):  # one pair: the labels as they were; several: numbered
        return label if pairs == 1 else f"{label}, pair {pair + 1}"

    for j in range(pairs):
        x, y = 2 * j, 2 * j + 1
        ax.plot(
            measured[:, x], measured[:, y], ".", ms=2, color=f"C{2 * j}", label=named("measured", j)
        )
        ax.plot(
            model[:, x], model[:, y], lw=0.7, color=f"C{2 * j + 3}", label=named("fitted model", j)
        )
    ax.set_aspect("equal")
    ax.set_xlabel("x / δ (stator frame)")
    ax.set_ylabel("y / δ")
    ax.set_title("(a) orbit")
    ax.legend(loc="upper right", fontsize="small")
    ax = fig.add_subplot(grid[0, 1])
    for j in range(pairs):
        for k, name in enumerate("xy"):
            c = 2 * j + k
            ax.plot(
                rev[shown],
                measured[shown, c],
                ".",
                ms=2,
                color=f"C{c}",
                label=named(f"{name} measured", j),
            )
            ax.plot(
                rev[shown],
                model[shown, c],
                lw=0.7,
                color=f"C{c + 2}",
                label=named(f"{name} fitted", j),
            )
    ax.set_ylabel("displacement / δ")
    ax.set_title("(b) waveforms")
    ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    ax = fig.add_subplot(grid[1, 1], sharex=ax)
    residual = measured - model
    for j in range(pairs):
        for k, name in enumerate("xy"):
            c = 2 * j + k
            ax.plot(rev[shown], residual[shown, c], ".", ms=2, color=f"C{c}", label=named(name, j))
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
