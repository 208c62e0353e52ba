"""The argument layer every subcommand shares: the parser whose errors are one line (exit
code 2), the argparse types, the common options (rotor, speed, step budget, integration,
initial state, output folder, --force) and the help's epilog."""

import argparse
import math
import textwrap

X0_CHOICES = ("static", "equilibrium", "centred")

FE_ONLY = ("rub_node", "rub", "probe_node", "modes", "imbalance", "stator_offset")
"""The destinations of the options that describe an FE rotor (`--rotor FILE`) only."""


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
    from .._model._controls import PARAM_FIELDS

    return PARAM_FIELDS + ("zeta",)


def fe_parameter_names() -> tuple[str, ...]:
    """The names `--set` and `--params` accept for an FE rotor (`--rotor`): the FERotor's
    one-rub parameters (delta, kc, mu, g and a flexible stator's stator_mass, stator_kx,
    stator_ky, stator_cx, stator_cy)."""
    from .._model._fe._rotor import ONE_RUB_PARAMETERS

    return ONE_RUB_PARAMETERS


def fe_controls() -> tuple[str, ...]:
    """The controls a sweep or a map of an FE rotor (`--rotor`) varies: the speed
    (speed_ratio, speed) and the FERotor's scalar fields (`fe_parameter_names`)."""
    return ("speed_ratio", "speed") + fe_parameter_names()


def rub_fields() -> tuple[str, ...]:
    """A rub's parameters (`rotorjax.Rub`'s, a flexible stator's among them), which an FE
    rotor's `--rub NAME:K` names ``NAME.<field>`` on the command line."""
    from .._model._elements._rub import RUB_PARAMETERS, STATOR_PARAMETERS

    return (*RUB_PARAMETERS, *STATOR_PARAMETERS)


def is_rub_parameter(name: str) -> bool:
    """Whether `name` is ``NAME.<field>``: a field of a rub NAME (`--rub NAME:K`; which
    rubs the rotor has is checked when it is built)."""
    element, sep, field = name.partition(".")
    return bool(sep) and element.isidentifier() and field in rub_fields()


def control(text: str) -> str:
    """An argparse type: a sweep's or map's control, one of a preset's (`rotorjax.CONTROLS`)
    or an FE rotor's (`fe_controls`), or a rub's parameter ``NAME.<field>`` (which the rotor
    takes is checked when it is built)."""
    from .. import CONTROLS

    known = tuple(dict.fromkeys(CONTROLS + fe_controls()))
    if text not in known and not is_rub_parameter(text):
        raise argparse.ArgumentTypeError(
            f"CONTROL must be one of {', '.join(known)} or a rub's NAME.<field> (--rub NAME:K; "
            f"{', '.join(rub_fields())}), got {text!r}"
        )
    return text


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
    """An argparse type: ``NAME=VALUE`` with NAME a RotorParams field (or zeta) or an FE
    rotor's scalar field, VALUE a finite number (which rotor takes NAME is checked when
    the rotor is built)."""
    name, sep, value = text.partition("=")
    name = name.strip()
    names, fe = parameter_names(), fe_parameter_names()
    if not sep:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    if name not in names + fe and not is_rub_parameter(name):
        raise argparse.ArgumentTypeError(
            f"unknown parameter {name!r} in {text!r}; one of {', '.join(names)} "
            f"(an FE rotor, --rotor: {', '.join(fe)}; with --rub NAME:K, NAME.<field> for "
            f"{', '.join(rub_fields())})"
        )
    return name, number(name, value)


def integer(text: str, lowest: int, what: str = "an integer") -> int:
    """`text` as an integer >= `lowest`; `argparse.ArgumentTypeError` naming `what`."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
    if value < lowest:
        raise argparse.ArgumentTypeError(f"expected {what} >= {lowest}, got {value}")
    return value


def node(text: str) -> int:
    """An argparse type: a node index, an integer >= 0 (its range is the rotor's)."""
    return integer(text, 0, "a node index")


def rub(text: str) -> tuple[str, int]:
    """An argparse type: ``NAME:K``, a rub named NAME (an identifier, `rotorjax.Rub`'s
    `name`) at node K."""
    name, sep, where = text.rpartition(":")
    if not sep or not name.isidentifier():
        raise argparse.ArgumentTypeError(
            f"expected NAME:K, NAME an identifier such as seal_1 and K a node, got {text!r}"
        )
    return name, node(where)


def unbalance(text: str) -> tuple[int, float, float]:
    """An argparse type: ``NODE:M_E[:PHASE]``, an FE rotor's unbalance at NODE, m_e in
    kg m and its phase in rad (default 0)."""
    parts = text.split(":")
    if len(parts) not in (2, 3):
        raise argparse.ArgumentTypeError(f"expected NODE:M_E[:PHASE] (kg m, rad), got {text!r}")
    where = node(parts[0])
    mass = number("M_E", parts[1])
    phase = number("PHASE", parts[2]) if len(parts) == 3 else 0.0
    return where, mass, phase


def offset(text: str) -> tuple[float, float]:
    """An argparse type: ``OX,OY``, the stator centre's offset in m."""
    parts = text.split(",")
    if len(parts) != 2:
        raise argparse.ArgumentTypeError(f"expected OX,OY (m), got {text!r}")
    return number("OX", parts[0]), number("OY", parts[1])


def short_number(value: float) -> str:
    """A number for a folder name: short where ``%g`` round-trips, exact otherwise."""
    text = f"{value:g}"
    return text if float(text) == value else repr(float(value))


def positive_int(text: str) -> int:
    return integer(text, 1)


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


def add_rotor(parser, *, preset_default=None, speed_required=False, speed_help="", probe_node=True):
    """The options every subcommand but demo shares: rotor (a preset, or an FE rotor file
    with its options; `probe_node`: with --probe-node), speed, output, step budget."""
    from .. import presets

    sources = parser.add_mutually_exclusive_group(required=preset_default is None)
    sources.add_argument(
        "--preset",
        choices=presets.NAMES,
        default=None,
        metavar="NAME",
        help=f"parameter set of the paper's Appendix A: {', '.join(presets.NAMES)}"
        + (f" (default: {preset_default})" if preset_default else "")
        + "; sym1 and sym2 need c or zeta, asym1 needs kxy",
    )
    sources.add_argument(
        "--rotor",
        metavar="FILE",
        help="an FE rotor instead of a preset: an .npz of M, K (and C, G), SI units, 4 DOFs "
        "a node (x, y, alpha, beta), or a ROSS rotor .toml (Rotor.save; needs the [ross] "
        "extra); with --rub-node and --set delta=, kc=, mu=, or with rubs --rub NAME:K and "
        "--set NAME.delta=, NAME.kc=, NAME.mu=",
    )
    parser.set_defaults(preset_default=preset_default, rotor_sha256=None)
    parser.add_argument(
        "--set",
        action="append",
        type=setting,
        metavar="NAME=VALUE",
        help="override one parameter (SI units), repeatable: any RotorParams field "
        "(m, kxx, kyy, kxy, c, e, delta, mu, kc, g) or zeta (sets c); with --rotor an FE "
        "rotor's scalar field (delta, kc, mu, g; with --rub NAME:K, NAME.delta, NAME.kc, "
        "NAME.mu, ...); applied after --params",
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
        default=None,
        metavar="N",
        help="integrator step budget per revolution (default: the library's, 4000, or "
        "more for an FE rotor whose highest natural frequency needs it)",
    )
    add_fe(parser, probe_node)


def add_fe(parser, probe_node: bool = True):
    """The options of an FE rotor (`--rotor FILE`): its rub node, observed node, modes and
    unbalance, the FERotor's arguments of the same names."""
    fe = parser.add_argument_group("an FE rotor (with --rotor)")
    fe.add_argument(
        "--rub-node", type=node, metavar="K", help="the node whose x, y meet the stator"
    )
    fe.add_argument(
        "--rub",
        action="append",
        type=rub,
        metavar="NAME:K",
        help="a rub named NAME at node K instead of --rub-node, repeatable (rubs at several "
        "nodes); its parameters --set NAME.delta=, NAME.kc=, NAME.mu= (a flexible stator: "
        "NAME.stator_mass=, NAME.stator_kx=, NAME.stator_ky=, NAME.stator_cx=, NAME.stator_cy=)",
    )
    if probe_node:
        fe.add_argument(
            "--probe-node",
            type=node,
            metavar="K",
            help="the node whose (u_x, u_x', u_y, u_y') the result holds (default: the rub node)",
        )
    fe.add_argument(
        "--modes",
        type=positive_int,
        metavar="K",
        help="keep the K lowest modes and the static correction (default: full order)",
    )
    fe.add_argument(
        "--imbalance",
        action="append",
        type=unbalance,
        metavar="NODE:M_E[:PHASE]",
        help="an unbalance m_e (kg m) at NODE, its phase in rad (default 0); repeatable",
    )
    fe.add_argument(
        "--stator-offset",
        type=offset,
        metavar="OX,OY",
        help="the stator centre's offset from the rotor's axis in m (default 0,0; the "
        "--rub-node rub's only, refused beside --rub); a flexible stator: --set stator_mass=, "
        "stator_kx=, stator_ky= (stator_cx=, stator_cy=)",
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


def initial_state(args, params=None):
    """The library's `x0` for ``--x0`` (centred: a zero state of `params`'s size)."""
    from .._model._rigid import as_model

    size = 4 if params is None else as_model(params).state_size
    return {"static": None, "equilibrium": "equilibrium", "centred": [0.0] * size}[args.x0]
