"""`rotorjax demo`: the paper's Fig. 4 case (period 2) as data and a figure."""

import argparse
import sys
import time
from pathlib import Path

from ._args import UserError, add_force, add_integration, epilog, formatter
from ._runs import checked, prepare, use_agg

OUTPUTS = ("fig04_period2.nc", "fig04_period2.png")


def add_parser(sub) -> None:
    demo = sub.add_parser(
        "demo",
        help="simulate the paper's Fig. 4 case and write data + PNG",
        description="Simulate Varney & Green (2015) Fig. 4 (symmetric set 1, c = 4820 N s/m, "
        "n = 1.54 omega_n) and write OUT/fig04_period2.nc (the result) and .png.",
        epilog=epilog("rotorjax demo --out demo-out", what=" (the solve failed)", run_folder=False),
        formatter_class=formatter,
    )
    demo.add_argument(
        "--out", default="rotorjax-out", metavar="DIR", help="output folder (default: %(default)s)"
    )
    add_force(demo, "the files of an earlier demo in DIR")
    add_integration(demo, 500, 40)
    demo.add_argument("--rotor", help=argparse.SUPPRESS)  # refused: the demo is a preset's
    demo.set_defaults(run=run)


def run(args) -> int:
    """Simulate symmetric set 1 at c = 4820 N s/m, n = 1.54 omega_n; write OUT/fig04_period2.nc
    and .png and print the last Poincaré points."""
    if args.rotor is not None:
        raise UserError(
            "--rotor: demo is the paper's Fig. 4 case; simulate an FE rotor with "
            "rotorjax simulate --rotor FILE"
        )
    use_agg()
    import numpy as np

    from .. import presets, save, simulate
    from ..plot import response_figure

    out = Path(args.out)
    prepare(out, args, OUTPUTS)
    params = presets.symmetric(1, c=4820.0)
    print(
        "rotorjax demo: Varney & Green (2015) Fig. 4, symmetric parameter set 1, "
        f"c = 4820.0 N s/m (zeta = {float(params.zeta):.3f}), n = 1.54 omega_n; "
        f"{args.revolutions} revolutions, keeping the last {args.keep}."
    )
    start = time.perf_counter()
    response = checked(simulate, params, 1.54, revolutions=args.revolutions, keep=args.keep)
    if not bool(response.success):
        print(f"rotorjax demo: the solve failed: {response.reason}", file=sys.stderr)
        return 1
    elapsed = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    data = out / "fig04_period2.nc"
    save(response, data, attrs={"case": "Varney & Green (2015) Fig. 4, period 2"})
    figure = out / "fig04_period2.png"
    response_figure(response).savefig(figure, dpi=120)
    print(
        f"  integrated in {elapsed:.2f} s (compilation included), {int(response.num_steps)} steps"
    )
    print("  Poincaré points (ux/delta, uy/delta), last 4 revolutions:")
    for point in np.asarray(response.poincare[-4:]):
        print(f"    {point[0] / float(params.delta):+.6f}  {point[2] / float(params.delta):+.6f}")
    print(f"  wrote {data}")
    print(f"  wrote {figure}")
    return 0
