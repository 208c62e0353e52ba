"""A flexible rotor rubbing at a seal, from a ROSS rotor (notebooks/09_flexible_rotor.ipynb
at full size): its Campbell diagram, a speed sweep through the first critical speed at the
rub node and at a bearing probe, and kc and mu identified from a noisy bearing-probe record.

The rotor is ROSS's `rotor_example()` (7 nodes, two disks at nodes 2 and 4, bearings at 0
and 6) with its bearings given damping (`BEARING_DAMPING`): ROSS's bearings there have
none, so the unbalance response at a critical speed would be unbounded and a transient
would never die out. The rub is at an interstage seal at midspan (node 3), the unbalance at
the disk of node 2, the probe at the bearing of node 0; the model keeps `MODES` modes
(`FAST_MODES` with --fast).

Writes (into `--out`, and in full mode the figures also into docs/gallery/): the Campbell
diagram, the two bifurcation diagrams, the identified fit's figure, and `flexible_rotor.md`
(the critical speeds, the sweep's summary, the fit against the truth), also written to
docs/gallery/flexible_rotor.md in full mode. Needs ROSS (the `[ross]` extra).

    python experiments/fe_flexible_rotor.py [--fast] [--out DIR]
"""

import contextlib
import io
import time

import matplotlib.pyplot as plt
import numpy as np
from _common import HERE, parse_args

import rotorjax as rj

BEARING_DAMPING = 1e3  # N s/m, each bearing, x and y
RUB_NODE, UNBALANCED_NODE, PROBE_NODE = 3, 2, 0
DELTA, KC, MU = 1e-4, 1e7, 0.1  # m, N/m, -
UNBALANCE = 1e-3  # kg m
MODES = 12
FAST_MODES = 4  # --fast: the same analyses on a smaller reduced model
FIT_SPEED = 100.0  # rad/s: a periodic (P1) rub, just above the first critical speed
NOISE = 0.01  # probe noise, in clearances


def ross_rotor():
    """ROSS's `rotor_example()` with damped bearings (module docstring)."""
    with contextlib.redirect_stdout(io.StringIO()):  # ross's import prints a REFPROP notice
        import ross
    base = ross.rotor_example()
    bearings = [
        ross.BearingElement(n=b.n, kxx=1e6, cxx=BEARING_DAMPING, scale_factor=2)
        for b in base.bearing_elements
    ]
    return ross.Rotor(base.shaft_elements, base.disk_elements, bearings)


def fe_rotor(ross, kc=KC, mu=MU, modes=MODES):
    return rj.FERotor.from_ross(
        ross,
        rub_node=RUB_NODE,
        delta=DELTA,
        kc=kc,
        mu=mu,
        imbalance={UNBALANCED_NODE: (UNBALANCE, 0.0)},
        modes=modes,
        probe_nodes=(PROBE_NODE,),
    )


def sizes(fast: bool) -> dict:
    if fast:
        return dict(
            speeds=4, revolutions=20, keep=4, record=60, samples=16, iterations=20, modes=FAST_MODES
        )
    return dict(
        speeds=9, revolutions=60, keep=10, record=60, samples=32, iterations=100, modes=MODES
    )


def bearing_record(rotor, size) -> rj.Orbit:
    """The settled response at the bearing probe at `FIT_SPEED`, `NOISE` delta of noise."""
    response = rj.simulate(
        rotor.observed_at(PROBE_NODE),
        speed=FIT_SPEED,
        revolutions=size["record"],
        keep=4,
        samples_per_revolution=size["samples"],
        rtol=1e-9,
        atol=1e-14,
        max_steps=100_000,
    ).check()
    w = np.asarray(response.waveform)
    rng = np.random.default_rng(1)
    x, y = (w[:, k] + NOISE * DELTA * rng.standard_normal(len(w)) for k in (0, 2))
    return rj.Orbit(np.asarray(response.t), x, y, FIT_SPEED)


def save(fig, name, places, dpi):
    for folder in places:
        fig.savefig(folder / name, dpi=dpi, bbox_inches="tight")
    plt.close(fig)


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    places = [args.out] if args.fast else [args.out, HERE.parent / "docs" / "gallery"]
    size = sizes(args.fast)
    ross = ross_rotor()
    rotor = fe_rotor(ross, modes=size["modes"])
    lines = ["# A flexible rotor rubbing at a seal", ""]
    lines += [
        "`python experiments/fe_flexible_rotor.py` (with the `[ross]` extra) writes this page",
        f"({'fast' if args.fast else 'full'} sizes). ROSS's `rotor_example()` with bearing "
        f"damping {BEARING_DAMPING:g} N s/m, a rub at node {RUB_NODE} (delta {DELTA:g} m, "
        f"kc {KC:g} N/m, mu {MU:g}), {UNBALANCE:g} kg m of unbalance at node "
        f"{UNBALANCED_NODE}, {size['modes']} modes; the probe at the bearing of node {PROBE_NODE}.",
        "",
    ]

    speeds = np.linspace(0.0, 800.0, 41)
    save(rj.plot.campbell(rotor, speeds, modes=6), "flexible_rotor_campbell.png", places, 70)
    critical = rotor.critical_speeds(speeds, modes=6)
    lines += ["![Campbell diagram](flexible_rotor_campbell.png)", ""]
    lines += ["| critical speed | rad/s |", "|---|---|"]
    lines += [f"| {k + 1} | {c:.2f} |" for k, c in enumerate(critical)]

    start = time.perf_counter()
    values = np.linspace(80.0, 120.0, size["speeds"])
    at_rub = rj.sweep(
        rotor, "speed", values, revolutions=size["revolutions"], keep=size["keep"], progress=False
    )
    # The same attractors observed at the bearing: each member continues from its state.
    at_probe = rj.sweep(
        rotor.observed_at(PROBE_NODE),
        "speed",
        values,
        revolutions=size["keep"],
        keep=size["keep"],
        x0=at_rub.final_state,
        progress=False,
    )
    seconds = time.perf_counter() - start
    for result, name, where in (
        (at_rub, "flexible_rotor_bifurcation_rub.png", f"the seal (node {RUB_NODE})"),
        (at_probe, "flexible_rotor_bifurcation_probe.png", f"the bearing (node {PROBE_NODE})"),
    ):
        fig = rj.plot.bifurcation_figure(result, coordinate="ux", markersize=2.0)
        fig.axes[0].set_title(f"speed sweep at {where}")
        fig.set_size_inches(7, 4)
        save(fig, name, places, 70)
    r_rub = np.hypot(*np.moveaxis(np.asarray(at_rub.poincare)[..., [0, 2]], -1, 0)) / DELTA
    r_probe = np.hypot(*np.moveaxis(np.asarray(at_probe.poincare)[..., [0, 2]], -1, 0)) / DELTA
    lines += [
        "",
        f"Speed sweep: {len(values)} speeds, {size['revolutions']} revolutions "
        f"({seconds:.0f} s with compilation); |u| / delta at the Poincare points:",
        "",
        "![at the seal](flexible_rotor_bifurcation_rub.png)",
        "",
        "![at the bearing](flexible_rotor_bifurcation_probe.png)",
        "",
        "| speed (rad/s) | seal max | bearing max | period at the seal |",
        "|---|---|---|---|",
    ]
    for k, n in enumerate(values):
        period = rj.poincare_period(at_rub.poincare[k], DELTA)
        lines.append(
            f"| {n:.1f} | {r_rub[k].max():.3f} | {r_probe[k].max():.3f} | "
            f"{period if period > 0 else 'aperiodic'} |"
        )

    record = bearing_record(rotor, size)
    guess = fe_rotor(ross, kc=1.3 * KC, mu=0.5 * MU, modes=size["modes"])
    fit = rj.identify(
        record,
        guess,
        fit=("kc", "mu"),
        node=PROBE_NODE,
        search="guess",
        max_iterations=size["iterations"],
    )
    save(rj.plot.fit_figure(fit), "flexible_rotor_fit.png", places, 60)
    lines += [
        "",
        f"Identified from {record.revolutions:.0f} revolutions at the bearing probe, "
        f"{FIT_SPEED:g} rad/s, noise {NOISE:g} delta; guess kc x 1.3, mu x 0.5; "
        f"success {bool(fit.success)}:",
        "",
        "| | truth | fitted | standard error | 95 % interval |",
        "|---|---|---|---|---|",
    ]
    for name, truth in (("kc", KC), ("mu", MU)):
        low, high = fit.interval(name)
        lines.append(
            f"| {name} | {truth:.6g} | {float(getattr(fit.params, name)):.6g} | "
            f"{float(fit.stderr[name]):.2g} | {low:.6g} to {high:.6g} |"
        )
    lines += ["", "![the fit](flexible_rotor_fit.png)", "", "```text", fit.summary(), "```"]
    text = "\n".join(lines) + "\n"
    for folder in places:
        (folder / "flexible_rotor.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
