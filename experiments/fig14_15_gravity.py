"""Figs. 14-15: when gravity matters. The gravity and imbalance terms of Eq. (13) against
shaft speed with the threshold speed, and symmetric set 2 (c = 4685.2 N s/m) with and
without gravity at n = 1.5, 2.5 and 3.5 omega_n."""

import matplotlib.pyplot as plt
import numpy as np
from _common import parse_args, run_case, save_response

import rotorjax as rj
from rotorjax.plot import gravity_figure

PANELS = ["fig15a", "fig15b", "fig15c", "fig15d", "fig15e", "fig15f"]


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    params = rj.presets.symmetric(2, c=4685.2)  # e = 0.8e-4 m, as in Fig. 14
    threshold = float(rj.gravity_threshold(params, ratio=0.1))
    print(f"gravity threshold (g/n^2 < 0.1 e): n / omega_n = {threshold:.3f} (paper: about 3)")
    fig = gravity_figure(params)
    fig.savefig(args.out / "fig14.png", dpi=110)
    plt.close(fig)

    cases = rj.presets.paper_cases()
    fig, axes = plt.subplots(3, 2, figsize=(8, 11), layout="constrained")
    theta = np.linspace(0, 2 * np.pi, 400)
    for ax, name in zip(axes.ravel(), PANELS):
        summary = run_case(cases[name], args.fast)
        save_response(summary, args.out)
        response = summary["response"]
        delta = float(response.params.delta)
        ax.plot(np.cos(theta), np.sin(theta), color="k", lw=1.2)
        tail = slice(-24 * response.samples_per_period, None)
        ax.plot(
            np.asarray(response.ux[tail]) / delta, np.asarray(response.uy[tail]) / delta, lw=0.6
        )
        ax.plot(
            response.poincare[:, 0] / delta, response.poincare[:, 2] / delta, ".", color="C3", ms=3
        )
        gravity = "with" if float(response.params.g) > 0 else "without"
        ax.set_title(
            f"({name[-1]}) {gravity} gravity, n = {cases[name].speed_ratio} ω_n: {summary['rotorjax']}",
            fontsize="small",
        )
        ax.set_aspect("equal")
        ax.set_xlabel("u_x / δ")
        ax.set_ylabel("u_y / δ")
    fig.savefig(args.out / "fig15.png", dpi=110)
    plt.close(fig)
    print(f"wrote Figs. 14-15 to {args.out}")


if __name__ == "__main__":
    main()
