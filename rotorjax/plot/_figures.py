r"""The figures rotordynamicists read: the cascade of a speed sweep, the orbit plot, and
Fig. 14 (gravity against imbalance).

Re-exported by `rotorjax.plot`. Axis units are chosen per figure: frequency in orders of
the shaft speed (`"order"`), Hz or cycles per minute (`"cpm"`); shaft speed as
$n/\bar\omega_n$ (`"ratio"`), rad/s or rpm. Every figure takes the result objects, so it
draws the same from a result in memory and from one read back by `rotorjax.load`.
"""

import math
from typing import NamedTuple

import matplotlib.pyplot as plt
import numpy as np

from .._model._gravity import gravity_forcing, gravity_threshold
from .._model._params import RotorParams
from .._model._rigid import as_model

FREQUENCY_UNITS = ("order", "Hz", "cpm")
SPEED_UNITS = ("ratio", "rad/s", "rpm")
_MICRONS = 1e6
_DELTA = r"\delta"
LABELS = {
    "ux": rf"$u_x/{_DELTA}$ (–)",
    "uy": rf"$u_y/{_DELTA}$ (–)",
    "r": rf"$r/{_DELTA}$ (–)",
    "x": rf"$x/{_DELTA}$ (–)",
    "y": rf"$y/{_DELTA}$ (–)",
}


def _check_unit(caller: str, kind: str, unit: str, allowed) -> None:
    if unit not in allowed:
        raise ValueError(f"{caller}: {kind} must be one of {', '.join(allowed)}; got {unit!r}")


def speed_in(unit: str, speed, omega_bar):
    """Shaft speed `speed` (rad/s) in `unit`: "ratio" ($n/\\bar\\omega_n$), "rad/s", "rpm"."""
    speed = np.asarray(speed, dtype=np.float64)
    if unit == "ratio":
        return speed / np.asarray(omega_bar, dtype=np.float64)
    if unit == "rad/s":
        return speed
    return speed * 60.0 / (2.0 * math.pi)


def speed_label(unit: str) -> str:
    return {
        "ratio": r"shaft speed $n/\bar\omega_n$ (–)",
        "rad/s": r"shaft speed $n$ (rad/s)",
        "rpm": r"shaft speed $n$ (rpm)",
    }[unit]


def frequency_in(unit: str, order, speed):
    """Frequency of `order` (multiples of the shaft speed `speed`, rad/s) in `unit`:
    "order", "Hz" or "cpm" (cycles per minute). Broadcasts `order` against `speed`."""
    order = np.asarray(order, dtype=np.float64)
    if unit == "order":
        return order * np.ones_like(np.asarray(speed, dtype=np.float64))
    hertz = order * np.asarray(speed, dtype=np.float64) / (2.0 * math.pi)
    return hertz if unit == "Hz" else 60.0 * hertz


def frequency_label(unit: str, signed: bool = True) -> str:
    tail = "; < 0: backward whirl" if signed else ""
    return {
        "order": f"frequency / shaft speed (orders{tail})",
        "Hz": f"frequency (Hz{tail})",
        "cpm": f"frequency (cycles/min{tail})",
    }[unit]


def cell_edges(values):
    """Cell edges around 1-D centres (for pcolormesh)."""
    v = np.asarray(values, dtype=np.float64)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    middle = (v[1:] + v[:-1]) / 2
    return np.concatenate([[2 * v[0] - middle[0]], middle, [2 * v[-1] - middle[-1]]])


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
    _check_unit(caller, "frequency_unit", frequency_unit, FREQUENCY_UNITS)
    _check_unit(caller, "speed_unit", speed_unit, SPEED_UNITS)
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
    amplitude = np.asarray(sweep.spectrum) * _MICRONS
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


def stator_centre(response):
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
        cx, cy = stator_centre(result)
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


def gravity_figure(
    params: RotorParams,
    speed_ratios=None,
    *,
    ratio: float = 0.1,
):
    r"""Fig. 14: the gravity and imbalance terms of Eq. (13) against shaft speed.

    Plots the imbalance amplitude $\epsilon$ and the gravity term $g/n^2$ (m) on a log scale
    against $n/\bar\omega_n$, with the threshold above which gravity is below `ratio`
    times imbalance (`gravity_threshold`).

    **Arguments:**

    - `params`: the `RotorParams` (uses `e`, `g` and $\bar\omega_n$).
    - `speed_ratios`: the speed ratios plotted; default 200 points from 0.5 to 6 or past
      the threshold.
    - `ratio`: the gravity-to-imbalance ratio that sets the threshold (0.1: the paper's
      "an order of magnitude").

    **Returns:** the matplotlib `Figure`.
    """
    threshold = float(gravity_threshold(params, ratio))
    if speed_ratios is None:
        speed_ratios = np.linspace(0.5, max(6.0, 1.5 * threshold), 200)
    speed_ratios = np.asarray(speed_ratios, dtype=np.float64)
    if speed_ratios.ndim != 1 or speed_ratios.size < 2 or np.any(~(speed_ratios > 0)):
        raise ValueError("gravity_figure: speed_ratios must be a 1-D array of values > 0")
    gravity = np.asarray(gravity_forcing(params, speed_ratios))
    imbalance = np.full_like(speed_ratios, float(params.e))

    fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
    ax.semilogy(speed_ratios, imbalance, label="imbalance, ε")
    ax.semilogy(speed_ratios, gravity, label="gravity, g / n²")
    ax.semilogy(speed_ratios, ratio * imbalance, ls=":", color="C0", lw=0.8, label=f"{ratio:g} ε")
    ax.axvline(
        threshold,
        ls="--",
        color="k",
        lw=0.8,
        label=rf"threshold $n/\bar\omega_n$ = {threshold:.3g}",
    )
    ax.set_xlabel(r"shaft speed ratio $n/\bar\omega_n$ (–)")
    ax.set_ylabel("forcing amplitude in Eq. (13) (m)")
    ax.set_title(f"Influence of gravity, ε = {float(params.e):.3g} m")
    ax.legend(fontsize="small")
    return fig
