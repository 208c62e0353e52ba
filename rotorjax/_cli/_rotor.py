"""The rotor of a run: `--preset` (or an FE rotor, `--rotor FILE`), then `--params FILE`,
then each `--set NAME=VALUE`."""

import argparse
import json

from ._args import (
    FE_ONLY,
    UserError,
    fe_parameter_names,
    is_rub_parameter,
    number,
    parameter_names,
)
from ._fe import fe_rotor, required, rubs

PARAMS_BYTES = 1 << 20
"""The most `--params` reads: a parameter file or a run record is a few kB."""


def read_json(path: str, flag: str = "--params"):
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


def read_params_file(path: str) -> dict[str, float]:
    """``--params FILE``: a JSON object of parameter values ({"c": 4820, "kc": 8e8}), or a
    run's params.json (its "params" object)."""
    data = read_json(path)
    if isinstance(data, dict) and isinstance(data.get("params"), dict):
        data = data["params"]  # a run record written by this command line
    if not isinstance(data, dict):
        raise UserError(f"--params: {path!r} must hold a JSON object of NAME: VALUE")
    names = parameter_names() + fe_parameter_names()
    unknown = sorted(n for n in set(data) - set(names) if not is_rub_parameter(n))
    if unknown:
        raise UserError(
            f"--params: unknown parameter(s) {', '.join(map(repr, unknown))} in {path!r}; "
            f"allowed: {', '.join(parameter_names())} (an FE rotor, --rotor: "
            f"{', '.join(fe_parameter_names())}; with --rub NAME:K, NAME.kc, ...)"
        )
    try:
        return {name: number(name, value) for name, value in data.items()}
    except argparse.ArgumentTypeError as error:
        raise UserError(f"--params: {error} in {path!r}") from None


def overrides(args) -> dict[str, float]:
    """The parameter values the user gave: the --params file, then each --set (later wins;
    c and zeta replace each other)."""
    given = {}
    sources = [read_params_file(args.params).items()] if args.params else []
    sources.append(args.set or [])
    for items in sources:
        for name, value in items:
            if name in ("c", "zeta"):
                given.pop("zeta" if name == "c" else "c", None)
            given[name] = value
    return given


def rotor(args, extra=None, speeds=None):
    """(RotorParams or FERotor, the user's overrides) from --preset (or --rotor and its
    options), --params and --set; `extra` are placeholders for a required value that a
    sweep varies anyway; `speeds`: a sweep's member speeds, where the control is the speed
    (an FE rotor whose bearings depend on speed is then one model per member)."""
    from .. import presets

    given = overrides(args)
    if args.rotor is not None:
        return fe_rotor(args, {**(extra or {}), **given}, speeds), given
    fe = [name for name in FE_ONLY if getattr(args, name, None) is not None]
    if fe:
        flags = ", ".join("--" + name.replace("_", "-") for name in fe)
        raise UserError(f"{flags}: for an FE rotor (--rotor FILE), not a preset")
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


def placeholders(args, varied) -> dict[str, float]:
    """Placeholders for the values a sweep or map varies that its rotor requires (an FE
    rotor's delta, kc, mu; a preset's c, kxy), so that they need not be given (`rotor`'s
    `extra`); with a flexible stator (a stator field given), its swept field too."""
    if args.rotor is None:
        return {v: 1.0 for v in varied if v in ("c", "kxy")}
    needed = required(args)
    given = overrides(args)
    if rubs(args):  # a rub's stator fields where any of that rub's is given
        flexible = {n.partition(".")[0] for n in given if n.partition(".")[2].startswith("stator_")}
        needed += tuple(v for v in varied if v.partition(".")[0] in flexible and "stator_" in v)
    elif any(name.startswith("stator_") for name in given):
        needed += tuple(n for n in fe_parameter_names() if n.startswith("stator_"))
    return {v: 1.0 for v in varied if v in needed}


def source(args) -> str:
    """The rotor of a run, in words: its preset, or its FE rotor file."""
    return f"preset {args.preset}" if args.rotor is None else f"rotor {args.rotor}"


def preset_value(preset: str, name: str):
    """The preset's own value of `name`, or None where the preset has none."""
    from .. import presets

    required = presets.REQUIRED.get(preset, ())
    if name == "zeta" or name in required:
        return None
    placeholder = {required[0]: 1.0} if required else {}  # only the required value unset
    return float(getattr(presets.by_name(preset, **placeholder), name))
