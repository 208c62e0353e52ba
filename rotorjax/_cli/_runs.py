"""Run folders and run records, and the calls into the library that every subcommand makes.

A run writes into its own folder `OUT/RUN/`, RUN naming the preset, every parameter set
differently from it and the command's own parts; `RUN/params.json` records the full
parameter set and every setting, `RUN/run.json` every argument, which `--params
RUN/run.json` reads back to repeat the run (`repeat`)."""

import argparse
import dataclasses
import hashlib
import json
import math
import os
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

from . import _fe
from ._args import (
    FE_ONLY,
    UserError,
    fe_parameter_names,
    number,
    parameter_names,
    short_number,
)
from ._rotor import preset_value, read_json

RUN_FORMAT = "rotorjax-run"
"""The `format` of a run record, RUN/run.json."""

# What each run folder holds, beside the run records.
RECORDS = ("run.json", "params.json")

# Arguments a run record leaves out: where the results go, whether to replace them, and
# the rotor sources, which it holds resolved (its `overrides`).
NOT_RECORDED = ("run", "argv", "command", "out", "force", "params", "set", "preset_default")


# ----------------------------------------------------------------------------------------
# Run folders


def speed_parts(speed: dict) -> list[str]:
    """The run-name parts of a speed choice (`given_speed`): ``ratio1.54`` or ``speed300``."""
    return [
        f"{'ratio' if name == 'speed_ratio' else 'speed'}{short_number(v)}"
        for name, v in speed.items()
    ]


def run_name(preset: str, given: dict, *parts: str, skip=()) -> str:
    """``PRESET_NAME1VALUE1_..._PARTS``: every parameter set differently from the preset,
    in RotorParams field order (zeta with c), then `parts`."""
    names = parameter_names()
    diffs = [
        f"{name}{short_number(value)}"
        for name, value in sorted(given.items(), key=lambda item: names.index(item[0]))
        if name not in skip and value != preset_value(preset, name)
    ]
    return _joined([preset, *diffs, *parts])


def folder_name(args, given: dict, *parts: str, skip=()) -> str:
    """The run folder's name: `run_name` of the preset, or for an FE rotor (--rotor) its
    file's stem and options (`_fe.label`, its rubs among them), every scalar given in the
    FERotor's field order (each rub's in turn), then `parts`."""
    if args.rotor is None:
        return run_name(args.preset, given, *parts, skip=skip)
    names = _fe.parameter_order(args)
    diffs = [
        f"{name}{short_number(given[name])}" for name in names if name in given and name not in skip
    ]
    return _joined([_fe.label(args), *diffs, *parts])


def _joined(parts: list[str]) -> str:
    """The parts of a run name joined by ``_``, without a path separator, and shortened
    past 120 characters (with a digest of the whole)."""
    name = "_".join(parts).replace("/", "-per-")
    if len(name) > 120:  # keep file-system limits; params.json holds the values
        digest = hashlib.sha256(name.encode()).hexdigest()[:12]
        name = f"{name[:100]}_{digest}"
    return name


def check_out(path: Path) -> None:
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


def prepare(folder: Path, args, outputs: tuple[str, ...], store: bool = False) -> None:
    """Check the output `folder` before any work, and claim it: where it holds the
    `outputs` of an earlier run, refuse unless --force, which removes them (and the sweep
    store, with `store`, so that the run starts afresh). A store alone is an interrupted
    sweep: left for the sweep to resume (it refuses one of a different definition)."""
    check_out(folder)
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


# ----------------------------------------------------------------------------------------
# Run records


@dataclasses.dataclass(frozen=True)
class Run:
    """One run of a subcommand: its parsed arguments, its rotor (a RotorParams), the
    parameter values the user gave (`overrides`) and its folder."""

    args: argparse.Namespace
    params: object
    given: dict
    folder: Path


def write_records(run: Run, **settings) -> Path:
    """Write ``RUN/params.json`` (the command, the preset, the user's overrides, the full
    parameter set and every setting) and ``RUN/run.json`` (every argument of the run, for
    `--params RUN/run.json` to repeat it); returns the path of params.json."""
    from .. import __version__
    from .._model._controls import PARAM_FIELDS

    args = run.args
    record = {
        "rotorjax": __version__,
        "command": args.command,
        "argv": list(args.argv),
        "preset": args.preset,
        "overrides": run.given,
    }
    if args.rotor is None:
        record["params"] = {name: float(getattr(run.params, name)) for name in PARAM_FIELDS}
        record["zeta"] = float(run.params.zeta)
    elif _fe.rubs(args):
        record["rotor"] = _fe.describe(args, run.params)
        record["params"] = _fe.values(args, run.params)
    else:
        record["rotor"] = _fe.describe(args, run.params)
        # The scalars the rotor has (a rigid stator's stator_* are None, left out); a
        # stack's (bearings that depend on speed) are every member's alike.
        rotor = _fe.one_member(run.params)
        values = {name: getattr(rotor, name) for name in fe_parameter_names()}
        record["params"] = {k: float(v) for k, v in values.items() if v is not None}
    record["settings"] = settings
    arguments = {k: v for k, v in vars(args).items() if k not in NOT_RECORDED}
    run_record = {
        "format": RUN_FORMAT,
        "rotorjax": __version__,
        "command": args.command,
        "argv": list(args.argv),
        "overrides": run.given,
        "arguments": arguments,
    }
    (run.folder / "run.json").write_text(json.dumps(run_record, indent=2) + "\n", encoding="utf-8")
    path = run.folder / "params.json"
    path.write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return path


def finite(value):
    """A float for JSON, None where it is not finite (standard JSON has no NaN or inf)."""
    value = float(value)
    return value if math.isfinite(value) else None


def finite_all(value):
    """`finite` of a number, or of each element of a vector."""
    import numpy as np

    value = np.asarray(value)
    return finite(value) if value.ndim == 0 else [finite(v) for v in value]


def run_record(argv: list[str]):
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
    data = read_json(path)
    if isinstance(data, dict) and data.get("format") != RUN_FORMAT and "argv" in data:
        beside = Path(path).with_name("run.json")
        data = read_json(str(beside)) if beside.is_file() else data
        path = str(beside) if beside.is_file() else path
    if not (isinstance(data, dict) and data.get("format") == RUN_FORMAT):
        return None
    arguments, overrides = data.get("arguments"), data.get("overrides")
    if not (isinstance(arguments, dict) and isinstance(overrides, dict)):
        raise UserError(f"--params: {path!r} is a run record without its arguments")
    return path, data


def repeat(parser, argv: list[str], path: str, record: dict):
    """The arguments of `argv` that repeats the run of `record`: what `argv` gives, and the
    record's value of every other argument (its parameters as --set)."""
    command = argv[0]
    if record.get("command") != command:
        raise UserError(f"--params: {path!r} records a {record.get('command')} run, not {command}")
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    sub = sub.choices[command]
    given = given_options(sub, argv[1:])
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
    # A preset given beside an FE rotor's record leaves the record's FE options out; a
    # rotor file given beside it is taken as it is now (not checked against the record).
    skip = (set(FE_ONLY) if "preset" in given else set()) | (
        {"rotor_sha256"} if "rotor" in given or "preset" in given else set()
    )
    for dest, value in record["arguments"].items():
        if dest in given or dest in skip or exclusive.get(dest) in taken or not hasattr(args, dest):
            continue
        setattr(args, dest, value)
    try:
        settings = [(name, number(name, v)) for name, v in record["overrides"].items()]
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


def given_options(parser, tokens: list[str]) -> set[str]:
    """The destinations of the options that `tokens` give (exact option strings, or
    ``--option=value``; abbreviations are off)."""
    strings = {s: a.dest for a in parser._actions for s in a.option_strings}
    given = set()
    for token in tokens:
        name = token.partition("=")[0] if token.startswith("--") else token
        if name in strings:
            given.add(strings[name])
    return given


# ----------------------------------------------------------------------------------------
# Calling the library


def checked(function, *args, **kwargs):
    """Call a library function that validates its arguments before any work: its
    ValueError/TypeError is bad input; its failure warning is left to the caller's report."""
    try:
        with warnings.catch_warnings():  # a failure is reported once, by the command line
            warnings.filterwarnings("ignore", r"rotorjax\.\w+: .*failed", RuntimeWarning)
            return function(*args, **kwargs)
    except (TypeError, ValueError) as error:
        raise UserError(str(error)) from None


def stored(folder: Path, function, *args, **kwargs):
    """`checked` for a sweep whose store is RUN/store: a store it refuses (a different
    sweep, another rotorjax) is bad input that --force clears."""
    try:
        return checked(function, *args, **kwargs)
    except UserError as error:
        if f"store {folder / 'store'}" in str(error):
            raise UserError(f"{error} (--force starts this run afresh)") from None
        raise


def use_agg():
    """Draw without a display (matplotlib's Agg backend)."""
    import matplotlib

    matplotlib.use("Agg")


def use_every_core():
    """One JAX device per CPU core for a sweep, unless XLA_FLAGS already chooses."""
    from .. import use_cpu_cores

    if "xla_force_host_platform_device_count" not in os.environ.get("XLA_FLAGS", ""):
        try:
            use_cpu_cores()  # one JAX device per core, set before JAX starts
        except RuntimeError:  # JAX already started in this process (main() called from Python)
            pass


def failed_members(command: str, failed: int, total: int, data: Path) -> int:
    """The exit code of a sweep with `failed` of `total` members failed: 1, said in one
    line on stderr, where any failed."""
    if not failed:
        return 0
    print(
        f"rotorjax {command}: error: {failed} of {total} members failed "
        f"(flagged in {data.name}: success)",
        file=sys.stderr,
    )
    return 1
