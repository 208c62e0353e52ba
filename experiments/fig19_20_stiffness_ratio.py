"""Figs. 19-20: direct stiffness asymmetry. Bifurcation diagram of asymmetric set 2 in
kxx/kyy (kyy fixed, n = 2 omega_bar of each member), and close views of its period-doubling
cascade and of a sudden transition to chaos.

The paper does not state Fig. 19's shaft speed; n = 2 omega_bar (its Fig. 13 case for the
same set) is assumed. At that speed the kxx/kyy = 0.8-1.0 end of the diagram is aperiodic,
whereas the paper describes a large periodic region near kxx/kyy = 1; the symmetric end
(kxx = kyy) is periodic only in windows of speed (measured: P1 at n/omega_bar = 1.0-1.2,
1.5, 1.6, 2.2, 2.25), so the difference may be the unstated speed."""

import numpy as np
from _common import parse_args, run_sweep

import rotorjax as rj

# The close views: windows of the kxx/kyy axis where Fig. 19 shows a period-doubling
# cascade (P1 -> P2 -> P4 near 0.42-0.46) and a sudden periodic-to-chaotic transition
# (near 0.79), placed by eye from rotorjax's full-size Fig. 19 (the paper gives no ranges).
ZOOMS = {"fig20a": (0.38, 0.52), "fig20b": (0.72, 0.84)}


def main(argv=None):
    args = parse_args(__file__, __doc__, argv)
    params = rj.presets.asymmetric(2)
    ratios = np.linspace(0.05, 1.0, 8 if args.fast else 400)
    run_sweep(
        args,
        "fig19",
        params,
        "kxx/kyy",
        ratios,
        speed_ratio=2.0,
        title="Fig. 19: asymmetric set 2, n = 2 ω̄",
    )
    for label, (lo, hi) in ZOOMS.items():
        run_sweep(
            args,
            label,
            params,
            "kxx/kyy",
            np.linspace(lo, hi, 8 if args.fast else 300),
            speed_ratio=2.0,
            title=f"Fig. {label[3:]}: kxx/kyy in [{lo}, {hi}]",
        )
    print(f"wrote Figs. 19-20 to {args.out}")


if __name__ == "__main__":
    main()
