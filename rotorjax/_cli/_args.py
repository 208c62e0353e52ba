"""The argument layer every subcommand shares: the parser whose errors are one line (exit
code 2), the argparse types, the common options (rotor, speed, step budget, integration,
initial state, output folder, --force) and the help's epilog."""

import argparse
import math
import textwrap

X0_CHOICES = ("static", "equilibrium", "centred")


class UserError(Exception):
    """Bad input: reported as ``rotorjax CMD: error: MESSAGE``, exit code 2."""


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (no usage block), exit code 2. Options
    are never abbreviated, so that a run record (`--params run.json`) knows exactly which
    options a command line gives."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def formatter(prog):
    return argparse.RawDescriptionHelpFormatter(prog, max_help_position=32)


# ----------------------------------------------------------------------------------------
# Argparse types


def parameter_names() -> tuple[str, ...]:
    """The names `--set` and `--params` accept: every RotorParams field, and zeta."""
    from .._controls import PARAM_FIELDS

    return PARAM_FIELDS + ("zeta",)


def number(name: str, value) -> float:
    """A finite float for parameter `name`; `argparse.ArgumentTypeError` otherwise."""
    if isinstance(value, bool):
        raise argparse.ArgumentTypeError(f"{name} must be a number, got {value!r}")
    try:
        result = float(value)
    except (TypeError, ValueError):
        raise argparse.ArgumentTypeError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(result):
        raise argparse.ArgumentTypeError(f"{name} must be finite, got {value!r}")
    return result


def setting(text: str) -> tuple[str, float]:
    """An argparse type: ``NAME=VALUE`` with NAME a RotorParams field (or zeta), VALUE a
    finite number."""
    name, sep, value = text.partition("=")
    name = name.strip()
    names = parameter_names()
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    if name not in names:
        raise argparse.ArgumentTypeError(
            f"unknown parameter {name!r} in {text!r}; one of {', '.join(names)}"
        )
    return name, number(name, value)


def positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"expected a finite number > 0, got {text!r}")
    return value


# ----------------------------------------------------------------------------------------
# The common options


def add_rotor(parser, *, preset_default=None, speed_required=False, speed_help=""):
    """The options every subcommand but demo shares: rotor, speed, output, step budget."""
    from .. import presets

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
        type=setting,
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
        type=positive_float,
        metavar="N",
        help=f"shaft speed as n / omega_bar{speed_help}",
    )
    group.add_argument(
        "--speed", type=positive_float, metavar="RAD_S", help="shaft speed n in rad/s"
    )
    parser.add_argument(
        "--max-steps",
        type=positive_int,
        default=4000,
        metavar="N",
        help="integrator step budget per revolution (default: %(default)s)",
    )


def add_out(parser, default):
    parser.add_argument(
        "--out",
        default=default,
        metavar="DIR",
        help="parent folder of the run folder DIR/RUN (default: %(default)s)",
    )
    add_force(parser, "the results of an earlier run in DIR/RUN")


def add_force(parser, what: str):
    parser.add_argument(
        "--force", action="store_true", help=f"replace {what} (refused without --force)"
    )


def add_integration(parser, revolutions, keep):
    parser.add_argument(
        "--revolutions",
        type=positive_int,
        default=revolutions,
        metavar="N",
        help="revolutions integrated in all (default: %(default)s)",
    )
    parser.add_argument(
        "--keep",
        type=positive_int,
        default=keep,
        metavar="N",
        help="last revolutions kept (default: %(default)s)",
    )


def add_x0(parser):
    parser.add_argument(
        "--x0",
        choices=X0_CHOICES,
        default="static",
        help="initial state: the linear support's static deflection (the paper's), the "
        "static equilibrium with contact, or the centred rotor (default: %(default)s)",
    )


def add_chunk_size(parser):
    parser.add_argument(
        "--chunk-size", type=positive_int, default=None, metavar="N", help="members per chunk"
    )


RUN_FOLDER = (
    "Output: the run folder DIR/RUN, RUN naming the preset, each parameter set differently "
    "from it, and the speed{more}; DIR/RUN/params.json holds the full parameter set and "
    "every setting, DIR/RUN/run.json every argument (repeat the run with --params "
    "DIR/RUN/run.json). A run folder that holds results is refused unless --force."
)
CODES = "Exit codes: 0 success, 1 a numerical failure{what}, 2 bad input or a missing file."


def epilog(*examples: str, more: str = "", what: str = "", run_folder: bool = True) -> str:
    """The help's epilog: the examples verbatim, then the output and exit-code paragraphs."""
    text = [RUN_FOLDER.format(more=more)] if run_folder else []
    text.append(CODES.format(what=what))
    lines = "\n".join(f"  {example}" for example in examples)
    return f"example:\n{lines}\n\n" + "\n".join(textwrap.fill(t, 88) for t in text)


# ----------------------------------------------------------------------------------------
# Reading the common options


def given_speed(args) -> dict:
    """``{"speed_ratio": ...}`` or ``{"speed": ...}`` from the mutually exclusive pair."""
    if args.speed is not None:
        return {"speed": args.speed}
    return {} if args.speed_ratio is None else {"speed_ratio": args.speed_ratio}


def initial_state(args):
    """The library's `x0` for ``--x0``."""
    return {"static": None, "equilibrium": "equilibrium", "centred": [0.0, 0.0, 0.0, 0.0]}[args.x0]
