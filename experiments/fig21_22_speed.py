"""Figs. 21-22: shaft speed as the control. Bifurcation diagrams of asymmetric sets 3
(kyy = 3 kxx) and 4 (kxx = 3 kyy) in n / omega_bar, return points of ux (Fig. 21) and uy
(Fig. 22)."""

import numpy as np
from _common import parse_args, run_sweep

import rotorjax as rj


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    speeds = np.linspace(0.5, 4.0, 8 if args.fast else 400)
    for i, panel in ((3, "a"), (4, "b")):
        run_sweep(
            args,
            f"fig21_22{panel}",
            rj.presets.asymmetric(i),
            "speed_ratio",
            speeds,
            coordinate=("ux", "uy"),
            title=f"Figs. 21{panel}/22{panel}: asymmetric set {i}",
        )
    print(f"wrote Figs. 21-22 to {args.out}")


if __name__ == "__main__":
    main()
