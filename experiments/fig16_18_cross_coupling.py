"""Figs. 16-18: cross-coupling stiffness kxy on asymmetric set 1 at n = 2 omega_bar. Orbits
for kxy/kyy = 0, 1/4, 1/2, 4/5, 1, 2 (Fig. 16), a close view of the chaotic attractor at
kxy = 2 kyy (Fig. 17), and the bifurcation diagram in kxy/kyy (Fig. 18)."""

import matplotlib.pyplot as plt
import numpy as np
from _common import orbit_grid, parse_args, run_sweep, sizes

import rotorjax as rj

PANELS = ["fig16a", "fig16b", "fig16c", "fig16d", "fig16e", "fig16f"]


def initial_states(params: rj.RotorParams, ratios: np.ndarray) -> np.ndarray:
    """The paper's initial state, the static deflection of the linear support, where it lies
    within two clearances of the centre; the centred rotor elsewhere.

    As kxy approaches 0.71 kyy the support matrix nears singularity and its static
    deflection runs far outside the stator (past it, a saddle). Started there, the rotor is
    thrown into full annular rub, which the model's fixed-direction friction drives off to
    infinity. Measured: from the static deflection, kxy/kyy = 0.5 (1.5 clearances out)
    gives Fig. 16c's period-5 orbit, while every member from kxy/kyy = 0.60 (2.9 clearances
    out) to 0.71 ran out of steps."""
    kxx, kyy, m, g = (float(getattr(params, f)) for f in ("kxx", "kyy", "m", "g"))
    kxy = ratios * kyy
    det = kxx * kyy - kxy**2
    safe = np.where(det > 0, det, 1.0)
    ux, uy = kxy * m * g / safe, -kxx * m * g / safe
    inside = (det > 0) & (np.hypot(ux, uy) < 2.0 * float(params.delta))
    zero = np.zeros_like(ux)
    return np.where(inside[:, None], np.stack([ux, zero, uy, zero], axis=-1), 0.0)


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    cases = rj.presets.paper_cases()

    def title(name, summary):
        return f"({name[-1]}) {cases[name].description.split(', ')[-1]}: {summary['rotorjax']}"

    attractor = orbit_grid(args, PANELS, (2, 3), title, "fig16.png")["fig16f"]

    # Fig. 17: the chaotic attractor's return points, many of them.
    case = cases["fig16f"]
    size = sizes(args.fast)
    more = rj.simulate(
        case.params,
        case.speed_ratio,
        revolutions=size["revolutions"] + (200 if args.fast else 3000),
        keep=200 if args.fast else 3000,
        samples_per_revolution=1,
        x0=attractor["response"].final_state,
    ).check()
    d = float(case.params.delta)
    fig, ax = plt.subplots(figsize=(6, 5), layout="constrained")
    ax.plot(more.poincare[:, 0] / d, more.poincare[:, 2] / d, ".", ms=1.5, color="C3")
    ax.set_xlabel(r"$u_x/\delta$")
    ax.set_ylabel(r"$u_y/\delta$")
    ax.set_title(
        f"Fig. 17: chaotic attractor, kxy = 2 kyy ({more.poincare.shape[0]} return points)"
    )
    fig.savefig(args.out / "fig17.png", dpi=110)
    plt.close(fig)

    # Fig. 18: bifurcation diagram in kxy/kyy.
    params = rj.presets.asymmetric(1, kxy=0.0)
    ratios = np.linspace(0.0, 2.0, 8 if args.fast else 400)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # the upper range is not positive definite
        run_sweep(
            args,
            "fig18",
            params,
            "kxy/kyy",
            ratios,
            speed_ratio=2.0,
            x0=initial_states(params, ratios),
            title="Fig. 18: asymmetric set 1, n = 2 ω̄",
        )
    print(f"wrote Figs. 16-18 to {args.out}")


if __name__ == "__main__":
    main()
