"""`rotorjax sweep`: a bifurcation diagram, Poincaré points against one control parameter;
resumable through the store RUN/store."""

import time
from pathlib import Path

from .._batch._members import check_sweep_control
from .._model._rigid import as_model
from ._args import (
    UserError,
    add_chunk_size,
    add_integration,
    add_out,
    add_rotor,
    add_x0,
    control,
    epilog,
    fe_controls,
    formatter,
    given_speed,
    initial_state,
    positive_int,
)
from ._fe import library_control, rubs
from ._rotor import overrides, placeholders, rotor, source
from ._runs import (
    RECORDS,
    Run,
    failed_members,
    folder_name,
    prepare,
    short_number,
    speed_parts,
    stored,
    use_agg,
    use_every_core,
    write_records,
)

OUTPUTS = RECORDS + ("sweep.nc", "bifurcation_ux.png", "bifurcation_uy.png", "cascade.png")


def add_parser(sub) -> None:
    sweep = sub.add_parser(
        "sweep",
        help="bifurcation diagram: Poincaré points against a parameter",
        description="Poincaré points of one member per value of a control parameter; "
        "resumable (the store RUN/store keeps finished chunks).",
        epilog=epilog(
            "rotorjax sweep --preset asym1 --param kxy/kyy --from 0 --to 2 --num 400 "
            "--x0 centred --out runs   (Fig. 18)",
            "rotorjax sweep --preset sym1 --set zeta=0.44 --param speed_ratio --from 1.3 "
            "--to 1.6 --num 100",
            "rotorjax sweep --rotor rotor.npz --rub-node 1 --set delta=1e-4 --set kc=1e7 "
            "--set mu=0.1 --imbalance 1:2e-4 --param speed_ratio --from 1.2 --to 1.8",
            "rotorjax sweep --rotor rotor.npz --rub seal_1:1 --rub seal_2:3 --set seal_1.delta=1e-4 "
            "--set seal_1.mu=0.1 --set seal_2.delta=2e-4 --set seal_2.kc=1e7 --set seal_2.mu=0.1 "
            "--imbalance 1:2e-4 --param seal_1.kc --from 1e6 --to 1e7",
            more=", the control, its range and the number of values",
            what=" (some members failed; they are flagged in sweep.nc)",
        ),
        formatter_class=formatter,
    )
    add_rotor(
        sweep,
        preset_default="asym2",
        speed_help=" of each member when the control is not the speed (default: 2, Figs. 18-20)",
    )
    sweep.add_argument(
        "--param",
        default="kxx/kyy",
        type=control,
        metavar="CONTROL",
        help="the control: speed_ratio, speed, a RotorParams field, kxx/kyy or "
        f"kxy/kyy (default: %(default)s; an FE rotor: {', '.join(fe_controls())}, the "
        "stator's with a flexible stator; with --rub NAME:K, NAME.kc, ...); a required "
        "value it varies need not be given",
    )
    sweep.add_argument("--from", dest="start", type=float, required=True, help="first value")
    sweep.add_argument("--to", dest="stop", type=float, required=True, help="last value")
    sweep.add_argument(
        "--num", type=positive_int, default=200, help="number of values (default: %(default)s)"
    )
    add_integration(sweep, 500, 100)
    add_x0(sweep)
    sweep.add_argument(
        "--mode",
        choices=("independent", "follow"),
        default="independent",
        help="independent members, or follow each from the previous (default: %(default)s)",
    )
    add_chunk_size(sweep)
    sweep.add_argument(
        "--coordinate",
        choices=("ux", "uy"),
        default="ux",
        help="coordinate drawn (default: %(default)s)",
    )
    sweep.add_argument(
        "--spectra",
        action="store_true",
        help="keep each member's full spectrum; draw the cascade (cascade.png)",
    )
    add_out(sweep, "rotorjax-sweep")
    sweep.set_defaults(run=run)


def _speed_and_varied(args) -> tuple[dict, str, set[str]]:
    """The speed each member runs at (none where the control is the speed), the parameter
    the control varies, and those the user must not also set (c and zeta for c)."""
    from .._model._controls import CONTROLS, RATIOS

    varied = RATIOS.get(args.param, (args.param,))[0]
    varies_speed = args.param in ("speed_ratio", "speed")
    allowed = fe_controls()
    # The controls of rubs --rub NAME:K are the rotor's, checked once it is built.
    if args.rotor is not None and not rubs(args) and args.param not in allowed:
        raise UserError(
            f"--param: an FE rotor sweeps one of {', '.join(allowed)}, got {args.param!r}"
        )
    if args.rotor is None and args.param not in CONTROLS:
        raise UserError(
            f"--param: {args.param} is a control of an FE rotor (--rotor FILE); a preset's "
            f"sweep varies one of {', '.join(CONTROLS)}"
        )
    speed = given_speed(args)
    if varies_speed and speed:
        raise UserError(f"--param {args.param} varies the speed: leave out --speed/--speed-ratio")
    if not varies_speed and not speed:
        speed = {"speed_ratio": 2.0}  # the paper's Figs. 18-20
    conflicts = {varied} | ({"c", "zeta"} if varied == "c" else set())
    if conflicts & set(overrides(args)):
        raise UserError(f"--param {args.param} varies {varied}: do not also set it")
    if args.num < 1:
        raise UserError(f"--num must be >= 1, got {args.num}")
    return speed, varied, conflicts


def run(args) -> int:
    """Sweep the control over its values; write RUN/sweep.nc, the bifurcation diagram (and
    the cascade, with --spectra) and the run records; exit 1 where members failed."""
    import numpy as np

    speed, varied, conflicts = _speed_and_varied(args)
    values = np.linspace(args.start, args.stop, args.num)
    speeds = values if args.param == "speed" else None
    params, given = rotor(args, extra=placeholders(args, [varied]), speeds=speeds)
    name = (
        args.param if args.rotor is None else library_control(args, params, "--param", args.param)
    )
    try:  # a stator field of a rotor without a flexible stator: before any output exists
        check_sweep_control("--param", name, as_model(params))
    except ValueError as error:
        raise UserError(str(error)) from None
    parts = [
        args.param,
        short_number(args.start),
        short_number(args.stop),
        str(args.num),
        *speed_parts(speed),
    ]
    folder = Path(args.out) / folder_name(args, given, *parts, skip=conflicts)
    prepare(folder, args, OUTPUTS, store=True)
    use_every_core()
    import jax

    use_agg()
    from .. import sweep

    settings = {"revolutions": args.revolutions, "keep": args.keep, "max_steps": args.max_steps}
    held = ", ".join(f"{k} = {v:g}" for k, v in speed.items())
    print(
        f"rotorjax sweep: {source(args)}, {args.param} from {args.start:g} to "
        f"{args.stop:g} ({args.num} values{', ' + held if held else ''}), {args.revolutions} "
        f"revolutions keeping {args.keep}, mode {args.mode}; {len(jax.devices())} device(s)"
    )
    start = time.perf_counter()
    result = stored(
        folder,
        sweep,
        params,
        name,
        values,
        mode=args.mode,
        x0=initial_state(args, params),
        chunk_size=args.chunk_size,
        store=folder / "store",
        spectra=args.spectra,
        **speed,
        **settings,
    )
    elapsed = time.perf_counter() - start
    settings["max_steps"] = result.max_steps  # the budget the members ran with
    record = write_records(
        Run(args, params, given, folder),
        control=args.param,
        values=values.tolist(),
        mode=args.mode,
        x0=args.x0,
        chunk_size=args.chunk_size,
        spectra=args.spectra,
        **speed,
        **settings,
    )
    data, figures = _write(args, folder, result)
    failed = int((~np.asarray(result.success)).sum())
    print(
        f"  {result.values.size} members in {elapsed:.1f} s (compilation included); {failed} failed"
    )
    for path in (record, data, *figures):
        print(f"  wrote {path}")
    print(f"  chunks in {folder / 'store'} (rerun to resume)")
    return failed_members("sweep", failed, result.values.size, data)


def _write(args, folder: Path, result) -> tuple[Path, list[Path]]:
    """Write RUN/sweep.nc, the bifurcation diagram of --coordinate and, with --spectra, the
    cascade; returns the data file and the figures."""
    from .. import save
    from ..plot import bifurcation_figure, cascade_figure

    data = folder / "sweep.nc"
    save(result, data)
    figures = [folder / f"bifurcation_{args.coordinate}.png"]
    bifurcation_figure(result, coordinate=args.coordinate).savefig(figures[0], dpi=150)
    if args.spectra:
        figures.append(folder / "cascade.png")
        cascade_figure(result, style="map").savefig(figures[-1], dpi=150)
    return data, figures
