"""Figs. 14-15: when gravity matters. The gravity and imbalance terms of Eq. (13) against
shaft speed with the threshold speed, and symmetric set 2 (c = 4685.2 N s/m) with and
without gravity at n = 1.5, 2.5 and 3.5 omega_n."""

import matplotlib.pyplot as plt
from _common import orbit_grid, parse_args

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

    def title(name, summary):
        gravity = "with" if float(cases[name].params.g) > 0 else "without"
        speed = cases[name].speed_ratio
        return f"({name[-1]}) {gravity} gravity, n = {speed} ω_n: {summary['rotorjax']}"

    orbit_grid(args, PANELS, (3, 2), title, "fig15.png")
    print(f"wrote Figs. 14-15 to {args.out}")


if __name__ == "__main__":
    main()
