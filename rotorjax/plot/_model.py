r"""Figures of a model alone, before any solve: the gravity and imbalance terms of Eq. (13)
against speed (Fig. 14), and a rotor's Campbell diagram and mode shapes without contact.

`campbell` and `mode_shape_figure` take a model with modes (an `FERotor`) and compute what
they draw with its `natural_frequencies`, `critical_speeds` and `mode_shapes`
(`rotorjax._model._fe._modal`), in rad/s.
"""

import matplotlib.pyplot as plt
import numpy as np

from .._model._fe._rotor import FERotor
from .._model._gravity import gravity_forcing, gravity_threshold
from .._model._params import RotorParams
from .._model._rigid import as_model


def _check_rotor(caller: str, rotor) -> None:
    try:
        has_modes = as_model(rotor, caller, "rotor").has_modes
    except TypeError:
        has_modes = False
    if not has_modes:
        raise TypeError(
            f"{caller}: rotor must be an FERotor (the figure draws its modes), got "
            f"{type(rotor).__name__}"
        )


def campbell(rotor: FERotor, speeds, *, modes: int | None = None, ax=None):
    r"""The Campbell diagram: the damped natural frequencies $\omega_d$ (rad/s) without
    contact against the shaft speed $\Omega$ (rad/s), the 1x line $\omega = \Omega$, and
    the critical speeds, where a branch crosses it, marked and labelled.

    The $k$-th line is the $k$-th lowest frequency at each speed (`natural_frequencies`),
    so where a forward and a backward branch cross, the two lines touch; the markers on
    each line say which way the mode whirls there (triangles up: forward, down: backward).
    The critical speeds are `rotor.critical_speeds(speeds, modes)`, solved, not read off
    the grid.

    **Arguments:**

    - `rotor`: the `FERotor`.
    - `speeds`: increasing shaft speeds (rad/s), at least two.
    - `modes`: how many of the lowest modes to draw (None: every one found at all speeds).
    - `ax`: a matplotlib `Axes` to draw into; default a new figure.

    **Returns:** the matplotlib `Figure`; its line labelled "critical speeds" holds them
    (`get_xdata()`).
    """
    _check_rotor("campbell", rotor)
    critical = rotor.critical_speeds(speeds, modes)
    speeds = np.asarray(speeds, dtype=np.float64)
    if modes is None:
        modes = min(rotor.natural_frequencies(n).size for n in speeds)
    if modes == 0:
        raise ValueError(
            "campbell: the rotor has no oscillating mode at every one of the speeds (every "
            "mode rigid-body or overdamped somewhere): nothing to draw"
        )
    found = [rotor.mode_shapes(n, modes) for n in speeds]
    frequencies = np.stack([m.frequencies for m in found])
    forward = np.stack([m.forward for m in found])
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 5), layout="constrained")
    else:
        fig = ax.figure
    for k in range(modes):
        (line,) = ax.plot(speeds, frequencies[:, k], lw=1.2, label=f"mode {k + 1}")
        for mask, marker in ((forward[:, k], "^"), (~forward[:, k], "v")):
            ax.plot(speeds[mask], frequencies[mask, k], marker, ms=3, color=line.get_color())
    ax.plot(speeds[[0, -1]], speeds[[0, -1]], "k--", lw=0.8, label="1x")
    ax.plot(critical, critical, "o", mfc="none", mec="k", ms=8, label="critical speeds")
    for i, n in enumerate(critical):  # labels alternately below and above the line
        offset = (6, -12) if i % 2 == 0 else (-34, 6)
        ax.annotate(f"{n:.4g}", (n, n), textcoords="offset points", xytext=offset)
    ax.set_xlabel(r"shaft speed $\Omega$ (rad/s)")
    ax.set_ylabel(r"damped natural frequency $\omega_d$ (rad/s)")
    ax.set_title("Campbell diagram (▲ forward, ▼ backward whirl)")
    ax.set_ylim(0.0, 1.05 * max(float(frequencies.max()), float(speeds[-1])))
    ax.legend(fontsize="small", ncol=2)
    return fig


def mode_shape_figure(rotor: FERotor, speed, *, modes: int | None = 4):
    r"""The `modes` lowest mode shapes at shaft speed `speed` (rad/s), one panel each:
    the $x$ and $y$ displacements along the nodes at the instant the largest translation
    peaks, $\operatorname{Re}$ of the shape scaled so that translation is 1
    (`FERotor.mode_shapes`). Each title gives $\omega_d$ (rad/s), the damping ratio and
    the whirl direction.

    **Arguments:**

    - `rotor`: the `FERotor`.
    - `speed`: the shaft speed (rad/s).
    - `modes`: how many of the lowest modes to draw; None for every oscillating mode.

    **Returns:** the matplotlib `Figure`.
    """
    _check_rotor("mode_shape_figure", rotor)
    found = rotor.mode_shapes(speed, modes)
    modes = found.frequencies.size
    if modes == 0:
        raise ValueError(
            f"mode_shape_figure: the rotor has no oscillating mode at speed {float(speed):g} "
            "rad/s (every mode rigid-body or overdamped): nothing to draw"
        )
    nodes = np.arange(rotor.nodes)
    fig, axes = plt.subplots(
        modes, 1, figsize=(7, 1.8 * modes + 0.6), sharex=True, squeeze=False, layout="constrained"
    )
    for k, ax in enumerate(axes[:, 0]):
        shape = found.shapes[k]
        ax.plot(nodes, shape[:, 0].real, "o-", label="x")
        ax.plot(nodes, shape[:, 1].real, "s--", label="y")
        ax.axhline(0.0, color="k", lw=0.5)
        whirl = "forward" if found.forward[k] else "backward"
        ax.set_title(
            f"mode {k + 1}: ω_d = {found.frequencies[k]:.4g} rad/s, "
            f"ζ = {np.round(found.damping_ratios[k], 4) + 0.0:.4f}, {whirl}",
            fontsize="medium",
        )
        ax.set_ylabel("shape (–)")
        ax.legend(fontsize="small", loc="upper right")
    axes[-1, 0].set_xlabel("node")
    axes[-1, 0].set_xticks(nodes)
    fig.suptitle(f"mode shapes at Ω = {float(speed):.4g} rad/s")
    return fig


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
