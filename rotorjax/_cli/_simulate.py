"""`rotorjax simulate`: one rotor at one speed, its Response, four-panel figure and regime."""

import sys
import time
from pathlib import Path

from ._args import (
    add_integration,
    add_out,
    add_rotor,
    add_x0,
    epilog,
    formatter,
    given_speed,
    initial_state,
    positive_int,
)
from . import _fe
from ._rotor import rotor
from ._runs import (
    RECORDS,
    Run,
    checked,
    folder_name,
    prepare,
    speed_parts,
    use_agg,
    write_records,
)

OUTPUTS = RECORDS + ("response.nc", "response.png")


def add_parser(sub) -> None:
    simulate = sub.add_parser(
        "simulate",
        help="simulate a preset or an FE rotor, write the result (.nc) + four-panel PNG, classify",
        description="Simulate one rotor at one speed; write RUN/response.nc (the Response: "
        "kept waveform, Poincaré points, parameters, units; rotorjax.load reads it), "
        "RUN/response.png and RUN/params.json.",
        epilog=epilog(
            "rotorjax simulate --preset sym1 --set c=4820 --speed-ratio 1.54 --out runs",
            "rotorjax simulate --rotor rotor.npz --rub-node 1 --set delta=1e-4 --set kc=1e7 "
            "--set mu=0.1 --imbalance 1:2e-4 --speed-ratio 1.5 --out runs",
            what=" (the solve failed)",
        ),
        formatter_class=formatter,
    )
    add_rotor(simulate, speed_required=True)
    add_integration(simulate, 1500, 96)
    simulate.add_argument(
        "--samples-per-revolution",
        type=positive_int,
        default=128,
        metavar="N",
        help="waveform samples per kept revolution (default: %(default)s)",
    )
    add_x0(simulate)
    add_out(simulate, "rotorjax-out")
    simulate.set_defaults(run=run)


def run(args) -> int:
    """Simulate, classify, write RUN/response.nc, RUN/response.png and the run records."""
    use_agg()
    from .. import classify, poincare_period, save, simulate
    from ..plot import response_figure

    params, given = rotor(args)
    speed = given_speed(args)
    folder = Path(args.out) / folder_name(args, given, *speed_parts(speed))
    prepare(folder, args, OUTPUTS)
    settings = {
        "revolutions": args.revolutions,
        "keep": args.keep,
        "samples_per_revolution": args.samples_per_revolution,
        "max_steps": args.max_steps,
    }
    start = time.perf_counter()
    response = checked(simulate, params, **speed, x0=initial_state(args, params), **settings)
    elapsed = time.perf_counter() - start
    if not bool(response.success):
        print(f"rotorjax simulate: error: the solve failed: {response.reason}", file=sys.stderr)
        return 1
    settings["max_steps"] = response.max_steps  # the budget the solve ran with
    verdict = classify(response)
    folder.mkdir(parents=True, exist_ok=True)
    record = write_records(Run(args, params, given, folder), **speed, x0=args.x0, **settings)
    data = folder / "response.nc"
    period = int(poincare_period(response.poincare, params.delta))
    save(response, data, attrs={"classification": verdict, "period": period})
    figure = folder / "response.png"
    response_figure(response, classification=verdict).savefig(figure, dpi=120)
    what = (
        f"{args.preset}, n = {float(response.speed_ratio):.6g} omega_bar, "
        f"zeta = {float(params.zeta):.4g}"
        if args.rotor is None
        else f"{args.rotor} ({params.nodes} nodes, {_fe.rubs_text(args, params)}), "
        f"n = {float(response.speed_ratio):.6g} omega_bar"
    )
    print(f"rotorjax simulate: {what}: {verdict}")
    print(f"  integrated {args.revolutions} revolutions in {elapsed:.2f} s (compilation included)")
    for path in (record, data, figure):
        print(f"  wrote {path}")
    return 0
