"""The `rotorjax` command line: `rotorjax demo`, and one subcommand per task.

Every subcommand but `demo` takes the same rotor description (`--preset`, `--set NAME=VALUE`,
`--params FILE`), the same speed choice (`--speed-ratio` xor `--speed`) and the same
integration names as the library (`--revolutions`, `--keep`, `--samples-per-revolution`,
`--max-steps`, per revolution). Each run writes into its own run folder `OUT/RUN/`, where
RUN names the preset, every parameter set differently from the preset, the speed (and
for a sweep the control and its range); `OUT/RUN/params.json` records the full parameter
set and every setting, `OUT/RUN/run.json` every argument (`--params OUT/RUN/run.json`
repeats the run exactly; options given beside it override the record). A run folder
that already holds results is refused (exit 2) unless `--force` is given, which replaces
them; the output folder is checked (created, written, removed again) before any work.

Each command writes its result as a netCDF file (`rotorjax.load` reads it back, plain
xarray opens it) next to its figures; `rotorjax plot FILE` redraws them.

Exit codes: 0 success; 1 a numerical failure (a solve failed, sweep members failed, a fit
that is not a success); 2 bad input (an argument, a parameter, a missing or unreadable
file), reported in one line on stderr before any output folder is created.
"""

import argparse
import json
import math
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

X0_CHOICES = ("static", "equilibrium", "centred")


class UserError(Exception):
    """Bad input: reported as ``rotorjax CMD: error: MESSAGE``, exit code 2."""


class _Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (no usage block), exit code 2. Options
    are never abbreviated, so that a run record (`--params run.json`) knows exactly which
    options a command line gives."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _formatter(prog):
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)


# ----------------------------------------------------------------------------------------
# The rotor: --preset, --params FILE, --set NAME=VALUE


def _parameter_names() -> tuple[str, ...]:
    from ._controls import PARAM_FIELDS

    return PARAM_FIELDS + ("zeta",)


def _setting(text: str) -> tuple[str, float]:
    """An argparse type: ``NAME=VALUE`` with NAME a RotorParams field (or zeta), VALUE a
    finite number."""
    name, sep, value = text.partition("=")
    name = name.strip()
    names = _parameter_names()
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    if name not in names:
        raise argparse.ArgumentTypeError(
            f"unknown parameter {name!r} in {text!r}; one of {', '.join(names)}"
        )
    return name, _number(name, value)


def _number(name: str, value) -> float:
    """A finite float for parameter `name`; `argparse.ArgumentTypeError` otherwise."""
    if isinstance(value, bool):
        raise argparse.ArgumentTypeError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"{name} must be finite, got {value!r}")
    return number


PARAMS_BYTES = 1 << 20
"""The most `--params` reads: a parameter file or a run record is a few kB."""

RUN_FORMAT = "rotorjax-run"
"""The `format` of a run record, RUN/run.json."""


def _read_json(path: str, flag: str = "--params"):
    """The JSON in `path`, read up to `PARAMS_BYTES` (a device or a huge file is refused,
    not read without bound)."""
    try:
        with open(path, "rb") as file:
            raw = file.read(PARAMS_BYTES + 1)
    except FileNotFoundError:
        raise UserError(f"{flag}: no such file {path!r}") from None
    except OSError as error:
        raise UserError(f"{flag}: cannot read {path!r}: {error.strerror or error}") from None
    if len(raw) > PARAMS_BYTES:
        raise UserError(f"{flag}: {path!r} is larger than {PARAMS_BYTES} bytes, not a JSON record")
    try:
        return json.loads(raw.decode("utf-8-sig"))
    except (json.JSONDecodeError, UnicodeDecodeError) as error:
        raise UserError(f"{flag}: {path!r} is not valid JSON ({error})") from None


def _read_params_file(path: str) -> dict[str, float]:
    """``--params FILE``: a JSON object of parameter values ({"c": 4820, "kc": 8e8}), or a
    run's params.json (its "params" object)."""
    data = _read_json(path)
    if isinstance(data, dict) and isinstance(data.get("params"), dict):
        data = data["params"]  # a run record written by this command line
    if not isinstance(data, dict):
        raise UserError(f"--params: {path!r} must hold a JSON object of NAME: VALUE")
    unknown = sorted(set(data) - set(_parameter_names()))
    if unknown:
        raise UserError(
            f"--params: unknown parameter(s) {', '.join(map(repr, unknown))} in {path!r}; "
            f"allowed: {', '.join(_parameter_names())}"
        )
    try:
        return {name: _number(name, value) for name, value in data.items()}
    except argparse.ArgumentTypeError as error:
        raise UserError(f"--params: {error} in {path!r}") from None


def _overrides(args) -> dict[str, float]:
    """The parameter values the user gave: the --params file, then each --set (later wins;
    c and zeta replace each other)."""
    given = {}
    sources = [_read_params_file(args.params).items()] if args.params else []
    sources.append(args.set or [])
    for items in sources:
        for name, value in items:
            if name in ("c", "zeta"):
                given.pop("zeta" if name == "c" else "c", None)
            given[name] = value
    return given


def _rotor(args, extra=None):
    """(RotorParams, the user's overrides) from --preset, --params and --set; `extra` are
    placeholders for a preset's required value that a sweep varies anyway."""
    from . import presets

    given = _overrides(args)
    required = presets.REQUIRED.get(args.preset, ())
    if required and not set(required) & (set(given) | set(extra or {})):
        flags = " or ".join(f"--set {name}=VALUE" for name in required)
        try:
            presets.by_name(args.preset)
        except TypeError as error:
            reason = str(error).partition(": ")[2]
        else:  # pragma: no cover - REQUIRED and the tables disagree
            reason = ""
        raise UserError(f"preset {args.preset} needs {flags}: {reason}")
    try:
        params = presets.by_name(args.preset, **{**(extra or {}), **given})
    except (TypeError, ValueError) as error:
        raise UserError(f"preset {args.preset}: {error}") from None
    return params, given


def _preset_value(preset: str, name: str):
    """The preset's own value of `name`, or None where the preset has none."""
    from . import presets

    required = presets.REQUIRED.get(preset, ())
    if name == "zeta" or name in required:
        return None
    placeholder = {required[0]: 1.0} if required else {}  # only the required value unset
    return float(getattr(presets.by_name(preset, **placeholder), name))


# ----------------------------------------------------------------------------------------
# Run folders


def _fmt(value: float) -> str:
    """A number for a folder name: short where ``%g`` round-trips, exact otherwise."""
    text = f"{value:g}"
    return text if float(text) == value else repr(float(value))


def _run_name(preset: str, given: dict, *parts: str, skip=()) -> str:
    """``PRESET_NAME1VALUE1_..._PARTS``: every parameter set differently from the preset,
    in RotorParams field order (zeta with c), then `parts`."""
    names = _parameter_names()
    diffs = [
        f"{name}{_fmt(value)}"
        for name, value in sorted(given.items(), key=lambda item: names.index(item[0]))
        if name not in skip and value != _preset_value(preset, name)
    ]
    name = "_".join([preset, *diffs, *parts]).replace("/", "-per-")
    if len(name) > 120:  # keep file-system limits; params.json holds the values
        import hashlib

        digest = hashlib.sha256(name.encode()).hexdigest()[:12]
        name = f"{name[:100]}_{digest}"
    return name


def _check_out(path: Path) -> None:
    """Refuse an output folder that cannot be created or written, before any work: the
    folders are made, a file written in the last, and all of it removed again (a refused
    run leaves nothing behind)."""
    made = []
    try:
        if path.exists() and not path.is_dir():
            raise UserError(f"--out: {str(path)!r} exists and is not a folder")
        missing = [path, *path.parents]
        missing = missing[: next(i for i, p in enumerate(missing) if p.exists())]
        for folder in reversed(missing):
            folder.mkdir()
            made.append(folder)
        descriptor, probe = tempfile.mkstemp(dir=path, prefix=".rotorjax-probe.")
        os.close(descriptor)
        os.unlink(probe)
    except OSError as error:
        raise UserError(
            f"--out: cannot create or write the folder {str(path)!r} "
            f"({error.strerror or error}); nothing was computed"
        ) from None
    finally:
        for folder in reversed(made):
            folder.rmdir()


def _prepare(folder: Path, args, outputs: tuple[str, ...], store: bool = False) -> None:
    """Check the output `folder` before any work, and claim it: where it holds the
    `outputs` of an earlier run, refuse unless --force, which removes them (and the sweep
    store, with `store`, so that the run starts afresh). A store alone is an interrupted
    sweep: left for the sweep to resume (it refuses one of a different definition)."""
    _check_out(folder)
    found = [name for name in outputs if (folder / name).exists()]
    if found and not args.force:
        raise UserError(
            f"{str(folder)!r} already holds the results of a run ({', '.join(found)}); pass "
            "--force to replace them, or choose another --out"
        )
    if args.force:
        for name in found:
            (folder / name).unlink()
        if store and (folder / "store").is_dir():
            shutil.rmtree(folder / "store")


# What each run folder holds, beside the run records.
RECORDS = ("run.json", "params.json")


def _record(run: Path, args, params, given, **settings) -> Path:
    """Write ``run/params.json`` (the command, the preset, the user's overrides, the full
    parameter set and every setting) and ``run/run.json`` (every argument of the run, for
    `--params run/run.json` to repeat it)."""
    from . import __version__
    from ._controls import PARAM_FIELDS

    record = {
        "rotorjax": __version__,
        "command": args.command,
        "argv": list(args.argv),
        "preset": args.preset,
        "overrides": given,
        "params": {name: float(getattr(params, name)) for name in PARAM_FIELDS},
        "zeta": float(params.zeta),
        "settings": settings,
    }
    arguments = {k: v for k, v in vars(args).items() if k not in _NOT_RECORDED}
    run_record = {
        "format": RUN_FORMAT,
        "rotorjax": __version__,
        "command": args.command,
        "argv": list(args.argv),
        "overrides": given,
        "arguments": arguments,
    }
    (run / "run.json").write_text(json.dumps(run_record, indent=2) + "\n", encoding="utf-8")
    path = run / "params.json"
    path.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return path


# Arguments a run record leaves out: where the results go, whether to replace them, and
# the rotor sources, which it holds resolved (its `overrides`).
_NOT_RECORDED = ("run", "argv", "command", "out", "force", "params", "set")


def _run_record(argv: list[str]):
    """`(path, record)` of the run record that `--params` names in `argv` (a run.json, or
    a params.json beside one), or None where `--params` names a parameter file."""
    path = None
    for i, token in enumerate(argv):
        if token == "--params" and i + 1 < len(argv):
            path = argv[i + 1]
        elif token.startswith("--params="):
            path = token.partition("=")[2]
    if path is None:
        return None
    data = _read_json(path)
    if isinstance(data, dict) and data.get("format") != RUN_FORMAT and "argv" in data:
        beside = Path(path).with_name("run.json")
        data = _read_json(str(beside)) if beside.is_file() else data
        path = str(beside) if beside.is_file() else path
    if not (isinstance(data, dict) and data.get("format") == RUN_FORMAT):
        return None
    arguments, overrides = data.get("arguments"), data.get("overrides")
    if not (isinstance(arguments, dict) and isinstance(overrides, dict)):
        raise UserError(f"--params: {path!r} is a run record without its arguments")
    return path, data


def _repeat(parser, argv: list[str], path: str, record: dict):
    """The arguments of `argv` that repeats the run of `record`: what `argv` gives, and the
    record's value of every other argument (its parameters as --set)."""
    command = argv[0]
    if record.get("command") != command:
        raise UserError(f"--params: {path!r} records a {record.get('command')} run, not {command}")
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    sub = sub.choices[command]
    given = _given(sub, argv[1:])
    # What the record supplies need not be given: check what is required after merging.
    required = [a for a in sub._actions if a.required]
    groups = [g for g in sub._mutually_exclusive_groups if g.required]
    for action in required:
        action.required = False
        if not action.option_strings:
            action.nargs, action.default = "?", None
    for group in groups:
        group.required = False
    args = parser.parse_args(argv)
    given |= {a.dest for a in sub._actions if not a.option_strings and getattr(args, a.dest, None)}
    exclusive = {a.dest: g for g in sub._mutually_exclusive_groups for a in g._group_actions}
    taken = {exclusive[d] for d in given if d in exclusive}
    for dest, value in record["arguments"].items():
        if dest in given or exclusive.get(dest) in taken or not hasattr(args, dest):
            continue
        setattr(args, dest, value)
    try:
        settings = [(name, _number(name, v)) for name, v in record["overrides"].items()]
    except argparse.ArgumentTypeError as error:
        raise UserError(f"--params: {error} in {path!r}") from None
    args.set, args.params = settings + (args.set or []), None
    for action in required:
        if getattr(args, action.dest) is None:
            name = "/".join(action.option_strings) or action.dest
            raise UserError(f"the argument {name} is required")
    for group in groups:
        if all(getattr(args, a.dest) is None for a in group._group_actions):
            names = " ".join(a.option_strings[0] for a in group._group_actions)
            raise UserError(f"one of the arguments {names} is required")
    return args


def _given(parser, tokens: list[str]) -> set[str]:
    """The destinations of the options that `tokens` give (exact option strings, or
    ``--option=value``; abbreviations are off)."""
    strings = {s: a.dest for a in parser._actions for s in a.option_strings}
    given = set()
    for token in tokens:
        name = token.partition("=")[0] if token.startswith("--") else token
        if name in strings:
            given.add(strings[name])
    return given


def _speed(args) -> dict:
    """``{"speed_ratio": ...}`` or ``{"speed": ...}`` from the mutually exclusive pair."""
    if args.speed is not None:
        return {"speed": args.speed}
    return {} if args.speed_ratio is None else {"speed_ratio": args.speed_ratio}


def _speed_part(speed: dict) -> list[str]:
    return [
        f"{'ratio' if name == 'speed_ratio' else 'speed'}{_fmt(v)}" for name, v in speed.items()
    ]


def _x0(args):
    return {"static": None, "equilibrium": "equilibrium", "centred": [0.0, 0.0, 0.0, 0.0]}[args.x0]


def _checked(function, *args, **kwargs):
    """Call a library function that validates its arguments before any work: its
    ValueError/TypeError is bad input; its failure warning is left to the caller's report."""
    import warnings

    try:
        with warnings.catch_warnings():  # a failure is reported once, by the command line
            warnings.filterwarnings("ignore", r"rotorjax\.\w+: .*failed", RuntimeWarning)
            return function(*args, **kwargs)
    except (TypeError, ValueError) as error:
        raise UserError(str(error)) from None


def _stored(run: Path, function, *args, **kwargs):
    """`_checked` for a sweep whose store is RUN/store: a store it refuses (a different
    sweep, another rotorjax) is bad input that --force clears."""
    try:
        return _checked(function, *args, **kwargs)
    except UserError as error:
        if f"store {run / 'store'}" in str(error):
            raise UserError(f"{error} (--force starts this run afresh)") from None
        raise


SWEEP_OUTPUTS = RECORDS + ("sweep.nc", "bifurcation_ux.png", "bifurcation_uy.png", "cascade.png")


def _agg():
    import matplotlib

    matplotlib.use("Agg")


# ----------------------------------------------------------------------------------------
# Subcommands: each one function, its parser in `_parsers`


def _demo(args) -> int:
    _agg()
    import numpy as np

    from . import presets, save, simulate
    from .plot import response_figure

    out = Path(args.out)
    _prepare(out, args, ("fig04_period2.nc", "fig04_period2.png"))
    params = presets.symmetric(1, c=4820.0)
    print(
        "rotorjax demo: Varney & Green (2015) Fig. 4, symmetric parameter set 1, "
        f"c = 4820.0 N s/m (zeta = {float(params.zeta):.3f}), n = 1.54 omega_n; "
        f"{args.revolutions} revolutions, keeping the last {args.keep}."
    )
    start = time.perf_counter()
    response = _checked(simulate, params, 1.54, revolutions=args.revolutions, keep=args.keep)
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


def _simulate(args) -> int:
    _agg()
    from . import classify, poincare_period, save, simulate
    from .plot import response_figure

    params, given = _rotor(args)
    speed = _speed(args)
    run = Path(args.out) / _run_name(args.preset, given, *_speed_part(speed))
    _prepare(run, args, RECORDS + ("response.nc", "response.png"))
    settings = {
        "revolutions": args.revolutions,
        "keep": args.keep,
        "samples_per_revolution": args.samples_per_revolution,
        "max_steps": args.max_steps,
    }
    start = time.perf_counter()
    response = _checked(simulate, params, **speed, x0=_x0(args), **settings)
    elapsed = time.perf_counter() - start
    if not bool(response.success):
        print(f"rotorjax simulate: error: the solve failed: {response.reason}", file=sys.stderr)
        return 1
    verdict = classify(response)
    run.mkdir(parents=True, exist_ok=True)
    record = _record(run, args, params, given, **speed, x0=args.x0, **settings)
    data = run / "response.nc"
    period = int(poincare_period(response.poincare, params.delta))
    save(response, data, attrs={"classification": verdict, "period": period})
    figure = run / "response.png"
    response_figure(response, classification=verdict).savefig(figure, dpi=120)
    print(
        f"rotorjax simulate: {args.preset}, n = {float(response.speed_ratio):.6g} omega_bar, "
        f"zeta = {float(params.zeta):.4g}: {verdict}"
    )
    print(f"  integrated {args.revolutions} revolutions in {elapsed:.2f} s (compilation included)")
    for path in (record, data, figure):
        print(f"  wrote {path}")
    return 0


def _sweep(args) -> int:
    from . import _sweep as sweeps
    from ._controls import RATIOS

    varied = RATIOS.get(args.param, (args.param,))[0]
    varies_speed = args.param in ("speed_ratio", "speed")
    speed = _speed(args)
    if varies_speed and speed:
        raise UserError(f"--param {args.param} varies the speed: leave out --speed/--speed-ratio")
    if not varies_speed and not speed:
        speed = {"speed_ratio": 2.0}  # the paper's Figs. 18-20
    conflicts = {varied} | ({"c", "zeta"} if varied == "c" else set())
    if conflicts & set(_overrides(args)):
        raise UserError(f"--param {args.param} varies {varied}: do not also set it")
    if args.num < 1:
        raise UserError(f"--num must be >= 1, got {args.num}")
    params, given = _rotor(args, extra={varied: 1.0} if varied in ("c", "kxy") else None)
    parts = [args.param, _fmt(args.start), _fmt(args.stop), str(args.num), *_speed_part(speed)]
    run = Path(args.out) / _run_name(args.preset, given, *parts, skip=conflicts)
    _prepare(run, args, SWEEP_OUTPUTS, store=True)

    if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
        try:
            sweeps.use_cpu_cores()  # one JAX device per core, set before JAX starts
        except RuntimeError:  # JAX already started in this process (main() called from Python)
            pass
    import jax
    import numpy as np

    _agg()
    from . import save
    from .plot import bifurcation_figure, cascade_figure

    values = np.linspace(args.start, args.stop, args.num)
    settings = {"revolutions": args.revolutions, "keep": args.keep, "max_steps": args.max_steps}
    held = ", ".join(f"{k} = {v:g}" for k, v in speed.items())
    print(
        f"rotorjax sweep: preset {args.preset}, {args.param} from {args.start:g} to "
        f"{args.stop:g} ({args.num} values{', ' + held if held else ''}), {args.revolutions} "
        f"revolutions keeping {args.keep}, mode {args.mode}; {len(jax.devices())} device(s)"
    )
    start = time.perf_counter()
    result = _stored(
        run,
        sweeps.sweep,
        params,
        args.param,
        values,
        mode=args.mode,
        x0=_x0(args),
        chunk_size=args.chunk_size,
        store=run / "store",
        spectra=args.spectra,
        **speed,
        **settings,
    )
    elapsed = time.perf_counter() - start
    record = _record(
        run,
        args,
        params,
        given,
        control=args.param,
        values=values.tolist(),
        mode=args.mode,
        x0=args.x0,
        chunk_size=args.chunk_size,
        spectra=args.spectra,
        **speed,
        **settings,
    )
    data = run / "sweep.nc"
    save(result, data)
    figure = run / f"bifurcation_{args.coordinate}.png"
    bifurcation_figure(result, coordinate=args.coordinate).savefig(figure, dpi=150)
    written = [record, data, figure]
    if args.spectra:
        written.append(run / "cascade.png")
        cascade_figure(result, style="map").savefig(written[-1], dpi=150)
    failed = int((~np.asarray(result.success)).sum())
    print(
        f"  {result.values.size} members in {elapsed:.1f} s (compilation included); {failed} failed"
    )
    for path in written:
        print(f"  wrote {path}")
    print(f"  chunks in {run / 'store'} (rerun to resume)")
    if failed:
        print(
            f"rotorjax sweep: error: {failed} of {result.values.size} members failed "
            f"(flagged in {data.name}: success)",
            file=sys.stderr,
        )
        return 1
    return 0


def _read_orbit(path: Path, speed, record=None):
    """The orbit file: .npz (t, x, y), or a CSV read with the probe-record options
    (`record`: time, probes, units, keyphasor, resample; default today's t,x,y in m)."""
    from . import Orbit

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


def _probes(text: str) -> dict:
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


def _add_probe_options(parser) -> None:
    """The probe-record options of `identify` (Orbit.from_csv's arguments)."""
    parser.add_argument(
        "--time", default="t", metavar="COLUMN", help="the time column, s (default: %(default)s)"
    )
    parser.add_argument(
        "--probes",
        type=_probes,
        default=None,
        metavar="COL:DEG,COL:DEG",
        help="two probe columns and their angles in degrees CCW from +x, "
        "e.g. a_um:45,b_um:135 (default: columns x, y on the axes)",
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


def _record_options(args) -> dict:
    return {
        "time": args.time,
        "probes": args.probes,
        "units": args.units,
        "keyphasor": args.keyphasor,
        "resample": args.resample,
    }


def _finite(value):
    """A float for JSON, None where it is not finite (standard JSON has no NaN or inf)."""
    value = float(value)
    return value if math.isfinite(value) else None


def _fit_values(result) -> dict:
    """The fitted values for fit.json: RotorParams fields, the phase (rad), the offset (m)."""
    values = {}
    for name in result.fit:
        if name == "imbalance_phase":
            values[name] = _finite(result.imbalance_phase)
        elif name == "probe_offset":
            values[name] = _finite_all(result.probe_offset)
        else:
            values[name] = _finite(getattr(result.params, name))
    return values


def _finite_all(value):
    import numpy as np

    value = np.asarray(value)
    return _finite(value) if value.ndim == 0 else [_finite(v) for v in value]


def _identify(args) -> int:
    _agg()
    from . import identify
    from .plot import fit_figure

    path = Path(args.orbit)
    guess, given = _rotor(args)
    speed = _speed(args)
    if "speed_ratio" in speed:
        speed = {"speed": args.speed_ratio * float(guess.omega_bar)}
    fit = tuple(s.strip() for s in args.fit.split(",") if s.strip())
    parts = [path.stem, "fit-" + "-".join(fit), *_speed_part(_speed(args))]
    run = Path(args.out) / _run_name(args.preset, given, *parts)
    _prepare(run, args, RECORDS + ("fit.json", "fit.nc", "fit.png", "compare.json"))
    orbit = _read_orbit(path, speed.get("speed"), _record_options(args))
    print(
        f"rotorjax identify: {path.name}, {orbit.revolutions:.1f} revolutions at "
        f"{float(orbit.speed):.6g} rad/s ({orbit.samples_per_revolution:.1f} samples/rev); "
        f"preset {args.preset}, fitting {', '.join(fit)}"
    )
    if args.compare:
        return _compare(args, orbit, guess, given, fit, run, path)
    result = _checked(
        identify,
        orbit,
        guess,
        fit,
        method=args.method,
        window_revolutions=args.window_revolutions,
        max_steps=args.max_steps,
        progress=sys.stderr.isatty(),  # stderr: errors only
    )
    print(result.summary())
    run.mkdir(parents=True, exist_ok=True)
    record = _record(
        run,
        args,
        guess,
        given,
        orbit=str(path),
        speed=float(orbit.speed),
        fit=list(fit),
        window_revolutions=args.window_revolutions,
        max_steps=args.max_steps,
        method=args.method,
    )
    values = run / "fit.json"
    values.write_text(
        json.dumps(
            {
                "success": bool(result.success),
                "reason": str(result.reason),
                "values": _fit_values(result),
                "stderr": {n: _finite_all(result.stderr[n]) for n in result.fit},
                "intervals": {
                    n: [_finite(v) for v in result.interval(n)]
                    for n in result.fit
                    if n not in ("imbalance_phase", "probe_offset")
                },
                "method": result.method,
                "period": result.period,
                "misfit_ratio": _finite(result.misfit_ratio),
                "misfit_threshold": _finite(result.misfit_threshold),
            },
            indent=2,
            allow_nan=False,
        )
        + "\n",
        encoding="utf-8",
    )
    figure = run / "fit.png"
    fit_figure(result).savefig(figure, dpi=120)
    from ._io import save

    data = save(result, run / "fit.nc")  # `rotorjax plot RUN/fit.nc` redraws the orbits
    for written in (record, values, data, figure):
        print(f"  wrote {written}")
    if not bool(result.success):
        print(
            f"rotorjax identify: error: the fit is not a success: {result.reason}", file=sys.stderr
        )
        return 1
    return 0


def _plot(args) -> int:
    """`rotorjax plot FILE`: redraw a result file written by `rotorjax.save` (or by any
    command here) as PNGs next to it, or in --out."""
    _agg()
    import matplotlib.pyplot as plt

    from .plot import redraw
    from ._io import load

    path = Path(args.file)
    out = Path(args.out) if args.out else path.parent
    _check_out(out)
    try:
        result = load(path)
        figures = redraw(result, delta=args.delta)
    except (FileNotFoundError, TypeError, ValueError) as error:
        raise UserError(str(error)) from None
    targets = {name: f"{path.stem}_{name}.png" for name in figures}
    _prepare(out, args, tuple(targets.values()))
    out.mkdir(parents=True, exist_ok=True)
    print(f"rotorjax plot: {path} holds a {type(result).__name__}")
    for name, figure in figures.items():
        target = out / targets[name]
        figure.savefig(target, dpi=args.dpi)
        plt.close(figure)
        print(f"  wrote {target}")
    return 0


def _add_plot_command(sub) -> None:
    plot = sub.add_parser(
        "plot",
        help="redraw a saved result file (.nc) as PNG figures",
        description="Redraw the figures of a result file written by rotorjax.save or by "
        "demo, simulate, sweep or identify: a response's four panels and orbit, a sweep's "
        "bifurcation diagrams (and cascade, with --spectra), a regime map (rotorjax map's "
        "map.nc), basins, a fit's orbits, a branch.",
        epilog=_epilog(
            "rotorjax plot runs/RUN/sweep.nc", what=" (unreadable file)", run_folder=False
        ),
        formatter_class=_formatter,
    )
    plot.add_argument("file", help="a result file (.nc)")
    plot.add_argument(
        "--out", default=None, metavar="DIR", help="output folder (default: the file's)"
    )
    plot.add_argument(
        "--delta",
        type=_positive_float,
        default=None,
        help="clearance (m), for a measured orbit file",
    )
    plot.add_argument(
        "--dpi", type=_positive_int, default=120, help="resolution (default: %(default)s)"
    )
    _add_force(plot, "figures drawn earlier from the same file")
    plot.set_defaults(run=_plot)


# The laws `rotorjax identify --compare` knows by name: (class, keyword arguments).
COMPARE_LAWS = {
    "linear": ("HardContact", {}),
    "hertz": ("HertzContact", {"exponent": 1.5}),
}


def _compare_laws(text: str) -> dict:
    from . import _contact

    names = [s.strip() for s in text.split(",") if s.strip()]
    unknown = [n for n in names if n not in COMPARE_LAWS]
    if len(names) < 2 or unknown or len(set(names)) != len(names):
        raise UserError(
            f"--compare takes two or more distinct laws of {', '.join(COMPARE_LAWS)}, got {text!r}"
        )
    return {n: getattr(_contact, COMPARE_LAWS[n][0])(**COMPARE_LAWS[n][1]) for n in names}


def _compare(args, orbit, guess, given, fit, run, path) -> int:
    """`identify --compare`: fit each named law, print the table, write RUN/compare.json;
    exit 1 when no law fitted."""
    from . import compare_contact_laws

    laws = _compare_laws(args.compare)
    comparison = _checked(
        compare_contact_laws,
        orbit,
        guess,
        laws=laws,
        fit=fit,
        method=args.method,
        window_revolutions=args.window_revolutions,
        max_steps=args.max_steps,
    )
    print(comparison)
    run.mkdir(parents=True, exist_ok=True)
    record = _record(
        run,
        args,
        guess,
        given,
        orbit=str(path),
        speed=float(orbit.speed),
        fit=list(fit),
        window_revolutions=args.window_revolutions,
        max_steps=args.max_steps,
        compare=list(laws),
        method=args.method,
    )
    table = comparison.to_dict()
    for row in table["laws"].values():
        for key in ("rms", "misfit_ratio", "misfit_threshold", "log_likelihood", "aic", "bic"):
            row[key] = _finite(row[key])
        for group in ("values", "stderr"):
            row[group] = {n: _finite(v) for n, v in row[group].items()}
    values = run / "compare.json"
    values.write_text(json.dumps(table, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    for written in (record, values):
        print(f"  wrote {written}")
    if not comparison.success:
        print(
            f"rotorjax identify: error: no law fitted the record: {comparison.reason}",
            file=sys.stderr,
        )
        return 1
    return 0


# ----------------------------------------------------------------------------------------
# Parsers


def _axis(text: str) -> tuple[str, float, float, int]:
    """``CONTROL:FROM:TO:NUM`` of `rotorjax map`'s --x and --y."""
    from ._controls import CONTROLS

    parts = text.split(":")
    if len(parts) != 4:
        raise argparse.ArgumentTypeError(f"expected CONTROL:FROM:TO:NUM, got {text!r}")
    name, start, stop, num = parts
    if name not in CONTROLS:
        raise argparse.ArgumentTypeError(
            f"CONTROL must be one of {', '.join(CONTROLS)}, got {name!r}"
        )
    try:
        start, stop, num = float(start), float(stop), int(num)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"FROM and TO must be numbers, NUM an integer: {text!r}"
        ) from None
    if not (math.isfinite(start) and math.isfinite(stop)) or num < 1:
        raise argparse.ArgumentTypeError(f"FROM, TO finite and NUM >= 1: {text!r}")
    return name, start, stop, num


def _map(args) -> int:
    """`rotorjax map`: a two-parameter sweep with exponents, its regime map and data."""
    from . import _sweep as sweeps
    from ._controls import RATIOS

    (xname, x0_, x1, xn), (yname, y0, y1, yn) = args.x, args.y
    if xname == yname:
        raise UserError("--x and --y must be different controls")
    speed = _speed(args)
    varies_speed = {xname, yname} & {"speed_ratio", "speed"}
    if varies_speed and speed:
        raise UserError("a map axis is the speed: leave out --speed/--speed-ratio")
    if not varies_speed and not speed:
        speed = {"speed_ratio": 2.0}
    varied = [RATIOS.get(n, (n,))[0] for n in (xname, yname)]
    if args.keep >= args.revolutions:
        raise UserError(f"--keep must be < --revolutions ({args.revolutions}), got {args.keep}")
    params, given = _rotor(args, extra={v: 1.0 for v in varied if v in ("c", "kxy")})
    parts = [
        "map",
        xname,
        _fmt(x0_),
        _fmt(x1),
        str(xn),
        yname,
        _fmt(y0),
        _fmt(y1),
        str(yn),
        *_speed_part(speed),
    ]
    run = Path(args.out) / _run_name(args.preset, given, *parts, skip=set(varied))
    _prepare(run, args, RECORDS + ("map.nc", "regime_map.png"), store=True)
    if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
        try:
            sweeps.use_cpu_cores()
        except RuntimeError:
            pass
    import numpy as np

    _agg()
    from ._io import save
    from .plot import regime_map

    xs, ys = np.linspace(x0_, x1, xn), np.linspace(y0, y1, yn)
    settings = {"revolutions": args.revolutions, "keep": args.keep, "max_steps": args.max_steps}
    print(
        f"rotorjax map: preset {args.preset}, {xname} {x0_:g}..{x1:g} ({xn}) x {yname} "
        f"{y0:g}..{y1:g} ({yn}), {args.revolutions} revolutions, exponents over the last "
        f"{args.keep}"
    )
    start = time.perf_counter()
    result = _stored(
        run,
        sweeps.sweep,
        params,
        {xname: xs, yname: ys},
        lyapunov=True,
        chunk_size=args.chunk_size,
        store=run / "store",
        **speed,
        **settings,
    )
    elapsed = time.perf_counter() - start
    record = _record(
        run,
        args,
        params,
        given,
        x=[xname, x0_, x1, xn],
        y=[yname, y0, y1, yn],
        chunk_size=args.chunk_size,
        **speed,
        **settings,
    )
    labels = result.classification
    data = save(result, run / "map.nc")  # `rotorjax plot RUN/map.nc` redraws the maps
    figure = run / "regime_map.png"
    regime_map(result).savefig(figure, dpi=120)
    failed = int((~np.asarray(result.success)).sum())
    kinds, counts = np.unique(labels, return_counts=True)
    print(
        f"  {xn * yn} members in {elapsed:.1f} s (compilation included); {failed} failed; "
        + ", ".join(f"{k} {c}" for k, c in zip(kinds, counts))
    )
    for path in (record, data, figure):
        print(f"  wrote {path}")
    if failed:
        print(
            f"rotorjax map: error: {failed} of {xn * yn} members failed (flagged in "
            f"{data.name}: success)",
            file=sys.stderr,
        )
        return 1
    return 0


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


def _add_rotor(parser, *, preset_default=None, speed_required=False, speed_help=""):
    """The options every subcommand but demo shares: rotor, speed, output, step budget."""
    from . import presets

    parser.add_argument(
        "--preset",
        choices=presets.NAMES,
        default=preset_default,
        required=preset_default is None,
        metavar="NAME",
        help=f"parameter set of the paper's Appendix A: {', '.join(presets.NAMES)}"
        + (" (default: %(default)s)" if preset_default else "")
        + "; sym1 and sym2 need c or zeta, asym1 needs kxy",
    )
    parser.add_argument(
        "--set",
        action="append",
        type=_setting,
        metavar="NAME=VALUE",
        help="override one parameter (SI units), repeatable: any RotorParams field "
        "(m, kxx, kyy, kxy, c, e, delta, mu, kc, g) or zeta (sets c); applied after --params",
    )
    parser.add_argument(
        "--params",
        metavar="FILE",
        help="JSON object of parameter values, e.g. "
        '{"c": 4820, "kc": 8e8}; or a run\'s run.json (or params.json), which repeats the run: '
        "its parameters and every setting, the options given beside it overriding them",
    )
    group = parser.add_mutually_exclusive_group(required=speed_required)
    group.add_argument(
        "--speed-ratio",
        type=_positive_float,
        metavar="N",
        help=f"shaft speed as n / omega_bar{speed_help}",
    )
    group.add_argument(
        "--speed", type=_positive_float, metavar="RAD_S", help="shaft speed n in rad/s"
    )
    parser.add_argument(
        "--max-steps",
        type=_positive_int,
        default=4000,
        metavar="N",
        help="integrator step budget per revolution (default: %(default)s)",
    )


def _add_out(parser, default):
    parser.add_argument(
        "--out",
        default=default,
        metavar="DIR",
        help="parent folder of the run folder DIR/RUN (default: %(default)s)",
    )
    _add_force(parser, "the results of an earlier run in DIR/RUN")


def _add_force(parser, what: str):
    parser.add_argument(
        "--force", action="store_true", help=f"replace {what} (refused without --force)"
    )


def _add_integration(parser, revolutions, keep):
    parser.add_argument(
        "--revolutions",
        type=_positive_int,
        default=revolutions,
        metavar="N",
        help="revolutions integrated in all (default: %(default)s)",
    )
    parser.add_argument(
        "--keep",
        type=_positive_int,
        default=keep,
        metavar="N",
        help="last revolutions kept (default: %(default)s)",
    )


def _add_x0(parser):
    parser.add_argument(
        "--x0",
        choices=X0_CHOICES,
        default="static",
        help="initial state: the linear support's static deflection (the paper's), the "
        "static equilibrium with contact, or the centred rotor (default: %(default)s)",
    )


RUN_FOLDER = (
    "Output: the run folder DIR/RUN, RUN naming the preset, each parameter set differently "
    "from it, and the speed{more}; DIR/RUN/params.json holds the full parameter set and "
    "every setting, DIR/RUN/run.json every argument (repeat the run with --params "
    "DIR/RUN/run.json). A run folder that holds results is refused unless --force."
)
CODES = "Exit codes: 0 success, 1 a numerical failure{what}, 2 bad input or a missing file."


def _epilog(*examples: str, more: str = "", what: str = "", run_folder: bool = True) -> str:
    """The help's epilog: the examples verbatim, then the output and exit-code paragraphs."""
    import textwrap

    text = [RUN_FOLDER.format(more=more)] if run_folder else []
    text.append(CODES.format(what=what))
    lines = "\n".join(f"  {example}" for example in examples)
    return f"example:\n{lines}\n\n" + "\n".join(textwrap.fill(t, 88) for t in text)


def _parsers(sub) -> None:
    demo = sub.add_parser(
        "demo",
        help="simulate the paper's Fig. 4 case and write data + PNG",
        description="Simulate Varney & Green (2015) Fig. 4 (symmetric set 1, c = 4820 N s/m, "
        "n = 1.54 omega_n) and write OUT/fig04_period2.nc (the result) and .png.",
        epilog=_epilog(
            "rotorjax demo --out demo-out", what=" (the solve failed)", run_folder=False
        ),
        formatter_class=_formatter,
    )
    demo.add_argument(
        "--out", default="rotorjax-out", metavar="DIR", help="output folder (default: %(default)s)"
    )
    _add_force(demo, "the files of an earlier demo in DIR")
    _add_integration(demo, 500, 40)
    demo.set_defaults(run=_demo)

    simulate = sub.add_parser(
        "simulate",
        help="simulate a preset, write the result (.nc) + four-panel PNG, classify",
        description="Simulate one rotor at one speed; write RUN/response.nc (the Response: "
        "kept waveform, Poincaré points, parameters, units; rotorjax.load reads it), "
        "RUN/response.png and RUN/params.json.",
        epilog=_epilog(
            "rotorjax simulate --preset sym1 --set c=4820 --speed-ratio 1.54 --out runs",
            what=" (the solve failed)",
        ),
        formatter_class=_formatter,
    )
    _add_rotor(simulate, speed_required=True)
    _add_integration(simulate, 1500, 96)
    simulate.add_argument(
        "--samples-per-revolution",
        type=_positive_int,
        default=128,
        metavar="N",
        help="waveform samples per kept revolution (default: %(default)s)",
    )
    _add_x0(simulate)
    _add_out(simulate, "rotorjax-out")
    simulate.set_defaults(run=_simulate)

    sweep = sub.add_parser(
        "sweep",
        help="bifurcation diagram: Poincaré points against a parameter",
        description="Poincaré points of one member per value of a control parameter; "
        "resumable (the store RUN/store keeps finished chunks).",
        epilog=_epilog(
            "rotorjax sweep --preset asym1 --param kxy/kyy --from 0 --to 2 --num 400 "
            "--x0 centred --out runs   (Fig. 18)",
            "rotorjax sweep --preset sym1 --set zeta=0.44 --param speed_ratio --from 1.3 "
            "--to 1.6 --num 100",
            more=", the control, its range and the number of values",
            what=" (some members failed; they are flagged in sweep.nc)",
        ),
        formatter_class=_formatter,
    )
    _add_rotor(
        sweep,
        preset_default="asym2",
        speed_help=" of each member when the control is not the speed (default: 2, Figs. 18-20)",
    )
    from ._controls import CONTROLS

    sweep.add_argument(
        "--param",
        default="kxx/kyy",
        choices=CONTROLS,
        metavar="CONTROL",
        help="the control: speed_ratio, speed, a RotorParams field, kxx/kyy or "
        "kxy/kyy (default: %(default)s); a required preset value it varies "
        "need not be given",
    )
    sweep.add_argument("--from", dest="start", type=float, required=True, help="first value")
    sweep.add_argument("--to", dest="stop", type=float, required=True, help="last value")
    sweep.add_argument(
        "--num", type=_positive_int, default=200, help="number of values (default: %(default)s)"
    )
    _add_integration(sweep, 500, 100)
    _add_x0(sweep)
    sweep.add_argument(
        "--mode",
        choices=("independent", "follow"),
        default="independent",
        help="independent members, or follow each from the previous (default: %(default)s)",
    )
    sweep.add_argument(
        "--chunk-size", type=_positive_int, default=None, metavar="N", help="members per chunk"
    )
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
    _add_out(sweep, "rotorjax-sweep")
    sweep.set_defaults(run=_sweep)

    regimes = sub.add_parser(
        "map",
        help="regime map: every member of a two-parameter grid classified",
        description="A two-parameter grid of members, each with its largest Lyapunov "
        "exponent; writes RUN/map.nc (classification, exponents, Poincaré points; `rotorjax plot` redraws it), "
        "RUN/regime_map.png and RUN/params.json; resumable (RUN/store).",
        epilog=_epilog(
            "rotorjax map --preset asym2 --x speed_ratio:1:3:200 --y kxx/kyy:0.05:1:200 --out DIR",
            more=", the two axes",
            what=" (some members failed; they are flagged in map.nc)",
        ),
        formatter_class=_formatter,
    )
    _add_rotor(
        regimes, preset_default="asym2", speed_help=" when neither axis is the speed (default: 2)"
    )
    regimes.add_argument(
        "--x",
        type=_axis,
        required=True,
        metavar="CONTROL:FROM:TO:NUM",
        help="horizontal axis, e.g. speed_ratio:1:3:200",
    )
    regimes.add_argument(
        "--y",
        type=_axis,
        required=True,
        metavar="CONTROL:FROM:TO:NUM",
        help="vertical axis, e.g. kxx/kyy:0.05:1:200",
    )
    _add_integration(regimes, 1000, 500)
    regimes.add_argument(
        "--chunk-size", type=_positive_int, default=None, metavar="N", help="members per chunk"
    )
    _add_out(regimes, "rotorjax-map")
    regimes.set_defaults(run=_map)

    ident = sub.add_parser(
        "identify",
        help="fit contact stiffness, friction (or other fields) to a measured orbit",
        description="Fit rotor parameters to a measured orbit (the periodic orbit to a periodic "
        "record, multiple shooting otherwise); the "
        "preset with --set/--params is the known rotor and the starting guess. Writes "
        "RUN/fit.json (values, standard errors, success, reason), RUN/fit.nc (the Fit), "
        "RUN/fit.png, RUN/params.json.",
        epilog=_epilog(
            "rotorjax identify orbit.csv --preset sym1 --set c=4820 --speed 562.3 --fit kc,mu",
            more=", the orbit file's name and the fitted fields",
            what=" (the fit is not a success)",
        ),
        formatter_class=_formatter,
    )
    ident.add_argument(
        "orbit",
        help="CSV with a header line naming its columns (default "
        "t,x,y in s and m; see --probes, --units, --keyphasor; '#' lines "
        "skipped), or .npz with t, x, y",
    )
    _add_rotor(ident, speed_help=" of the guess (a CSV needs a speed; an npz may hold it)")
    ident.add_argument("--fit", default="kc,mu", help="fields to fit (default: %(default)s)")
    ident.add_argument(
        "--method",
        choices=("auto", "periodic", "shooting"),
        default="auto",
        help="steady-state fit of the periodic orbit, multiple shooting, or "
        "auto: steady-state for a periodic record (default: %(default)s)",
    )
    ident.add_argument(
        "--window-revolutions",
        type=_positive_float,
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
    _add_probe_options(ident)
    _add_out(ident, "rotorjax-fit")
    ident.set_defaults(run=_identify)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = _Parser(
        prog="rotorjax",
        description=__doc__,
        formatter_class=_formatter,
        epilog="example:\n  rotorjax simulate --preset sym1 --set c=4820 --speed-ratio 1.54\n"
        "  rotorjax COMMAND --help   (each command's options and an example)",
    )
    parser.add_argument("--version", action="version", version=f"rotorjax {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _parsers(sub)
    _add_plot_command(sub)
    return parser


def main(argv=None) -> int:
    """Run the command line on `argv` (default `sys.argv[1:]`); returns the exit code."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser()
    try:
        record = _run_record(argv) if argv and not argv[0].startswith("-") else None
        args = parser.parse_args(argv) if record is None else _repeat(parser, argv, *record)
    except SystemExit as stop:  # argparse: --help, --version (0) or a usage error (2)
        return stop.code if isinstance(stop.code, int) else 2
    except UserError as error:
        print(f"rotorjax {argv[0]}: error: {error}", file=sys.stderr)
        return 2
    args.argv = argv
    try:
        return args.run(args)
    except UserError as error:
        print(f"rotorjax {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
