"""`rotorjax identify`: fit rotor parameters to a measured orbit (a CSV probe record or an
npz of t, x, y); the preset with --set/--params is the known rotor and the guess."""

import argparse
import json
import sys
from pathlib import Path

from ._args import (
    UserError,
    add_out,
    add_rotor,
    epilog,
    formatter,
    given_speed,
    node,
    positive_float,
    positive_int,
)
from ._compare import COMPARE_LAWS, compare
from ._fe import library_fit, rubs
from ._rotor import rotor, source
from ._runs import (
    RECORDS,
    Run,
    checked,
    finite,
    finite_all,
    folder_name,
    prepare,
    speed_parts,
    use_agg,
    write_records,
)

OUTPUTS = RECORDS + ("fit.json", "fit.nc", "fit.png", "compare.json")


# ----------------------------------------------------------------------------------------
# The orbit file


def probe_columns(text: str) -> dict:
    """`--probes a_um:45,b_um:135` -> {"a_um": 45.0, "b_um": 135.0}."""
    probes = {}
    for item in (part.strip() for part in text.split(",") if part.strip()):
        name, sep, angle = item.rpartition(":")
        try:
            if not sep or not name:
                raise ValueError
            probes[name.strip()] = float(angle)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"expected COLUMN:DEGREES[,COLUMN:DEGREES], got {item!r} in {text!r}"
            ) from None
    return probes


def probe_pair(text: str) -> tuple:
    """`--pair 3:x3,y3` -> (3, ("x3", "y3")): a node and its x and y probe columns."""
    node_text, sep, columns = text.partition(":")
    names = [c.strip() for c in columns.split(",")]
    try:
        node = int(node_text)
        if not sep or node < 0 or len(names) != 2 or not all(names):
            raise ValueError
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected NODE:X_COLUMN,Y_COLUMN (a node >= 0 and its x and y probe columns), "
            f"got {text!r}"
        ) from None
    return node, tuple(names)


def add_probe_options(parser) -> None:
    """The probe-record options of `identify` (Orbit.from_csv's arguments)."""
    parser.add_argument(
        "--time", default="t", metavar="COLUMN", help="the time column, s (default: %(default)s)"
    )
    parser.add_argument(
        "--probes",
        type=probe_columns,
        default=None,
        metavar="COL:DEG,COL:DEG",
        help="two probe columns and their angles in degrees CCW from +x, "
        "e.g. a_um:45,b_um:135 (default: columns x, y on the axes)",
    )
    parser.add_argument(
        "--pair",
        type=probe_pair,
        action="append",
        default=None,
        metavar="NODE:XCOL,YCOL",
        help="an FE rotor's probe pair: its node and its x and y columns (on the axes); "
        "repeat it for a record of several pairs, fitted together (instead of --probes "
        "and --node)",
    )
    parser.add_argument(
        "--units",
        default="m",
        choices=("m", "mm", "um", "mil"),
        help="unit of the displacement columns (default: %(default)s)",
    )
    parser.add_argument(
        "--keyphasor",
        default=None,
        metavar="COLUMN",
        help="once-per-revolution pulse column: speed and t = 0 from its "
        "rising edges (then --speed is optional)",
    )
    parser.add_argument(
        "--resample", action="store_true", help="resample a non-uniformly sampled record"
    )


def record_options(args) -> dict:
    """Orbit.from_csv's probe-record arguments from the options of `add_probe_options`."""
    pairs = getattr(args, "pair", None)
    if pairs:
        if args.probes is not None:
            raise UserError("--pair: give the probe columns by --pair or by --probes, not both")
        nodes = [node for node, _ in pairs]
        if len(set(nodes)) != len(nodes):
            raise UserError(f"--pair: each node once, got nodes {nodes}")
    return {
        "time": args.time,
        "probes": dict(pairs) if pairs else args.probes,
        "units": args.units,
        "keyphasor": args.keyphasor,
        "resample": args.resample,
    }


def read_orbit(path: Path, speed, record=None):
    """The orbit file: .npz (t, x, y), or a CSV read with the probe-record options
    (`record`: time, probes, units, keyphasor, resample; default today's t,x,y in m)."""
    from .. import Orbit

    record = record or {}
    if not path.is_file():
        raise UserError(f"no such orbit file {str(path)!r}")
    try:
        if path.suffix == ".npz":
            return Orbit.from_npz(path, speed=speed)
        if speed is None and record.get("keyphasor") is None:
            raise UserError(
                "--speed or --speed-ratio (or a --keyphasor column) is required for a CSV orbit"
            )
        return Orbit.from_csv(path, speed=speed, **record)
    except (OSError, ValueError, TypeError, KeyError) as error:
        raise UserError(f"cannot read the orbit {str(path)!r}: {error}") from None


# ----------------------------------------------------------------------------------------
# The command


def add_parser(sub) -> None:
    ident = sub.add_parser(
        "identify",
        help="fit contact stiffness, friction (or other fields) to a measured orbit",
        description="Fit rotor parameters to a measured orbit (the periodic orbit to a periodic "
        "record, multiple shooting otherwise); the "
        "preset with --set/--params is the known rotor and the starting guess. Writes "
        "RUN/fit.json (values, standard errors, success, reason), RUN/fit.nc (the Fit), "
        "RUN/fit.png, RUN/params.json.",
        epilog=epilog(
            "rotorjax identify orbit.csv --preset sym1 --set c=4820 --speed 562.3 --fit kc,mu",
            "rotorjax identify bearing.csv --rotor rotor.npz --rub-node 1 --set delta=1e-4 "
            "--set kc=1e7 --set mu=0.1 --node 0 --speed 300 --fit kc,mu",
            more=", the orbit file's name and the fitted fields",
            what=" (the fit is not a success)",
        ),
        formatter_class=formatter,
    )
    ident.add_argument(
        "orbit",
        help="CSV with a header line naming its columns (default "
        "t,x,y in s and m; see --probes, --units, --keyphasor; '#' lines "
        "skipped), or .npz with t, x, y",
    )
    add_rotor(
        ident,
        speed_help=" of the guess (a CSV needs a speed; an npz may hold it)",
        probe_node=False,
    )
    ident.add_argument(
        "--node",
        type=node,
        default=None,
        metavar="K",
        help="an FE rotor's node the record was taken at, a bearing probe's say (default: "
        "the rub node); an FE rotor is fitted by either --method",
    )
    ident.add_argument("--fit", default="kc,mu", help="fields to fit (default: %(default)s)")
    ident.add_argument(
        "--method",
        choices=("auto", "periodic", "harmonic_balance", "shooting"),
        default="auto",
        help="steady-state fit of the periodic orbit (periodic: the k-revolution map; "
        "harmonic_balance: its Fourier series), multiple shooting, or auto: steady-state "
        "for a periodic record (default: %(default)s)",
    )
    ident.add_argument(
        "--harmonics",
        type=positive_int,
        default=None,
        metavar="H",
        help="with --method harmonic_balance: the harmonics of the orbit's period "
        "(default: 32 a revolution)",
    )
    ident.add_argument(
        "--window-revolutions",
        type=positive_float,
        default=0.5,
        metavar="W",
        help="revolutions per shooting window (default: %(default)s)",
    )
    ident.add_argument(
        "--compare",
        default=None,
        metavar="LAWS",
        help="fit each contact law named (comma-separated, of "
        f"{', '.join(COMPARE_LAWS)}) and rank them by BIC; writes "
        "RUN/compare.json instead of fit.json",
    )
    add_probe_options(ident)
    add_out(ident, "rotorjax-fit")
    ident.set_defaults(run=run)


def run(args) -> int:
    """Read the orbit, fit (or compare laws, with --compare), write RUN/fit.nc and the run
    records as soon as the fit returns, then fit.json, the summary and fit.png; exit 1
    where the fit is not a success or a step after it failed (fit.nc is kept)."""
    use_agg()
    from .. import identify, save

    path = Path(args.orbit)
    guess, given = rotor(args)
    if args.node is not None and args.rotor is not None:
        from .._model._params import ParameterError

        try:
            guess.observed_at(args.node)
        except ParameterError as error:
            raise UserError(f"--node: {error}") from None
    speed = given_speed(args)
    if "speed_ratio" in speed:
        speed = {"speed": args.speed_ratio * float(guess.omega_bar)}
    fit = tuple(s.strip() for s in args.fit.split(",") if s.strip())
    parts = [path.stem, "fit-" + "-".join(fit), *speed_parts(given_speed(args))]
    if rubs(args):  # a rub's NAME.kc as the library names it
        fit = library_fit(args, guess, fit)
    if args.node is not None:
        parts.insert(1, f"node{args.node}")
    folder = Path(args.out) / folder_name(args, given, *parts)
    prepare(folder, args, OUTPUTS)
    if args.pair and args.node is not None:
        raise UserError("--pair: each pair names its node; give --pair or --node, not both")
    orbit = read_orbit(path, speed.get("speed"), record_options(args))
    first = orbit[0] if isinstance(orbit, tuple) else orbit  # several pairs: one clock
    pairs = f", {len(orbit)} probe pairs" if isinstance(orbit, tuple) else ""
    print(
        f"rotorjax identify: {path.name}, {first.revolutions:.1f} revolutions at "
        f"{float(first.speed):.6g} rad/s ({first.samples_per_revolution:.1f} samples/rev"
        f"{pairs}); {source(args)}, fitting {', '.join(fit)}"
    )
    if args.compare:
        return compare(Run(args, guess, given, folder), path, orbit, fit)
    result = checked(
        identify,
        orbit,
        guess,
        fit,
        method=args.method,
        window_revolutions=args.window_revolutions,
        max_steps=args.max_steps,
        progress=sys.stderr.isatty(),  # stderr: errors only
        node=args.node,
        harmonics=args.harmonics,
    )
    folder.mkdir(parents=True, exist_ok=True)
    # The fit first, as the library returned it: every later step reads it, and a step that
    # fails (an interval, the figure) must not lose minutes of fitting.
    written = [save(result, folder / "fit.nc")]  # `plot` redraws it
    written.append(
        write_records(
            Run(args, guess, given, folder),
            orbit=str(path),
            speed=float(first.speed),
            fit=list(fit),
            window_revolutions=args.window_revolutions,
            max_steps=args.max_steps,
            method=args.method,
            node=args.node,
            harmonics=args.harmonics,
            pairs=[[node, list(columns)] for node, columns in args.pair or []],
        )
    )
    failed = _after_fit(folder, result, written)
    for path in written:
        print(f"  wrote {path}")
    if failed:
        print(
            f"rotorjax identify: error: {'; '.join(failed)}, after the fit (kept in "
            f"{folder / 'fit.nc'})",
            file=sys.stderr,
        )
        return 1
    if not bool(result.success):
        print(
            f"rotorjax identify: error: the fit is not a success: {result.reason}", file=sys.stderr
        )
        return 1
    return 0


def _after_fit(folder: Path, result, written: list) -> list[str]:
    """The steps that follow a saved fit: fit.json, the printed summary, fit.png, each
    tried whatever the others do; what each writes joins `written`. Returns what failed,
    in words (empty when nothing did)."""
    from ..plot import fit_figure

    def figure():
        fit_figure(result).savefig(folder / "fit.png", dpi=120)
        return folder / "fit.png"

    steps = {
        "fit.json": lambda: written.append(_write_fit(folder / "fit.json", result)),
        "the summary": lambda: print(result.summary()),
        "fit.png": lambda: written.append(figure()),
    }
    failed = []
    for what, step in steps.items():
        try:
            step()
        except Exception as error:  # the fit is saved: report the step, keep the rest
            failed.append(f"writing {what} failed ({type(error).__name__}: {error})")
    return failed


def _fit_values(result) -> dict:
    """The fitted values for fit.json: RotorParams fields, the phase (rad), the offset (m)."""
    values = {}
    for name in result.fit:
        if name == "imbalance_phase":
            values[name] = finite(result.imbalance_phase)
        elif name == "probe_offset":
            values[name] = finite_all(result.probe_offset)
        else:
            values[name] = finite(result.value(name))
    return values


def _write_fit(path: Path, result) -> Path:
    """Write fit.json: success, reason, the values, their standard errors and intervals,
    the method, the period and the misfit against its threshold (JSON without NaN)."""
    table = {
        "success": bool(result.success),
        "reason": str(result.reason),
        "values": _fit_values(result),
        "stderr": {n: finite_all(result.stderr[n]) for n in result.fit},
        "intervals": {
            n: [finite(v) for v in result.interval(n)]
            for n in result.fit
            if n not in ("imbalance_phase", "probe_offset")
        },
        "method": result.method,
        "period": result.period,
        "misfit_ratio": finite(result.misfit_ratio),
        "misfit_threshold": finite(result.misfit_threshold),
    }
    path.write_text(json.dumps(table, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    return path
