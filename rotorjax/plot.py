"""Figures of a response, in the layout of the paper's Figs. 3-13.

Every function returns a matplotlib `Figure`; saving it is the caller's choice. Import
matplotlib's backend as you like before calling (the CLI uses Agg).
"""

import matplotlib.pyplot as plt
import numpy as np

from ._solve import Response


def _amplitude_spectrum(signal: np.ndarray, samples_per_period: int):
    """One-sided amplitude spectrum of whole revolutions, frequency in orders of n."""
    n = signal.shape[-1]
    window = np.hanning(n)
    amplitude = 2.0 * np.abs(np.fft.rfft((signal - signal.mean()) * window)) / window.sum()
    order = np.fft.rfftfreq(n, d=1.0 / samples_per_period)
    return order, amplitude


def response_figure(response: Response, *, coordinate: str = "r", max_order: float = 5.0):
    """The paper's four panels for one `Response`.

    (a) waveform of r/delta (or ux/delta, uy/delta) over the kept revolutions with the
    contact threshold r/delta = 1; (b) orbit uy/delta against ux/delta with the clearance
    circle and the Poincaré points; (c) amplitude spectra of ux, uy against frequency in
    orders of the shaft speed (log scale); (d) the Poincaré section.

    **Arguments:**

    - `response`: a successful `Response` (a failed one raises `RuntimeError`).
    - `coordinate`: the waveform panel's quantity, "r", "ux" or "uy".
    - `max_order`: the spectrum's upper frequency in orders of n.

    **Returns:** the matplotlib `Figure`.
    """
    response.check()
    if coordinate not in ("r", "ux", "uy"):
        raise ValueError(f"response_figure: coordinate must be 'r', 'ux' or 'uy', got {coordinate!r}")
    delta = float(response.params.delta)
    revolutions = np.asarray(response.tau) / (2 * np.pi)
    ux = np.asarray(response.ux) / delta
    uy = np.asarray(response.uy) / delta
    wave = {"r": np.hypot(ux, uy), "ux": ux, "uy": uy}[coordinate]
    px = np.asarray(response.poincare[:, 0]) / delta
    py = np.asarray(response.poincare[:, 2]) / delta

    fig, axes = plt.subplots(2, 2, figsize=(10, 8), layout="constrained")
    ax = axes[0, 0]
    ax.plot(revolutions, wave, lw=0.8)
    if coordinate == "r":
        ax.axhline(1.0, ls="--", color="k", lw=0.8, label="contact, r/δ = 1")
        ax.legend(loc="lower right", fontsize="small")
    ax.set_xlabel("shaft revolutions, nt / 2π")
    ax.set_ylabel({"r": "r / δ", "ux": "u_x / δ", "uy": "u_y / δ"}[coordinate])
    ax.set_title("(a) waveform")

    ax = axes[0, 1]
    theta = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1.5, label="clearance")
    ax.plot(ux, uy, lw=0.6)
    ax.plot(px, py, "o", color="C3", ms=4, label="Poincaré points")
    ax.set_aspect("equal")
    ax.set_xlabel("u_x / δ")
    ax.set_ylabel("u_y / δ")
    ax.set_title("(b) orbit")
    ax.legend(loc="upper right", fontsize="small")

    ax = axes[1, 0]
    for signal, label in ((ux, "u_x"), (uy, "u_y")):
        order, amplitude = _amplitude_spectrum(signal * delta, response.samples_per_period)
        sel = (order > 0) & (order <= max_order)
        ax.semilogy(order[sel], amplitude[sel], lw=0.8, label=label)
    ax.set_xlabel("frequency / shaft speed")
    ax.set_ylabel("amplitude (m)")
    ax.set_title("(c) spectrum")
    ax.legend(fontsize="small")

    ax = axes[1, 1]
    ax.plot(px, py, ".", color="C3", ms=3)
    ax.set_xlabel("u_x / δ")
    ax.set_ylabel("u_y / δ")
    ax.set_title("(d) Poincaré section")

    ratio = float(response.speed_ratio)
    fig.suptitle(f"n / ω̄ = {ratio:.4g}, ζ = {float(response.params.zeta):.4g}")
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
            ax.plot(float(event.value), state, markers[event.kind], color="k", mfc="none",
                    ms=7, label=None if label in labelled else label)  # fmt: skip
            labelled.add(label)
        for child in branch.children:
            draw(child, colour_index + 1)

    for i, branch in enumerate(branches):
        draw(branch, 2 * i)
    ax.set_xlabel(name)
    ax.set_ylabel(f"{coordinate.replace('u', 'u_')} / δ at τ = 2πk")
    ax.legend(fontsize="small")
    return fig
