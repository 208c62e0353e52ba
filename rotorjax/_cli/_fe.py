"""An FE rotor on the command line: `--rotor FILE` (an .npz of M, K, C, G, or a ROSS rotor
.toml) with `--rub-node` (one rub) or rubs `--rub NAME:K`, `--probe-node`, `--modes`,
`--imbalance` and the contact scalars of `--set`, built into a `rotorjax.FERotor`.

A rub `--rub NAME:K` is `rotorjax.Rub(K, ..., name=NAME)`; its parameters are
``NAME.<field>`` (`--set seal_1.kc=1e7`, `sweep --param seal_1.kc`, `identify --fit
seal_1.kc`), the library's names for a rotor with several elements. A rotor of one `--rub`,
whose only element the library names by its fields alone (`kc`), keeps the same spelling
here (`controls` maps it).

The file's SHA-256 goes into the run record: repeating a run from its run.json refuses a
rotor file that has changed since (`--rotor FILE` given beside `--params` runs the file as
it is now)."""

import hashlib
import io
from pathlib import Path

from ._args import UserError, fe_parameter_names, rub_fields, short_number

MATRICES = ("M", "K", "C", "G")
"""The arrays an FE rotor's .npz may hold (M and K required)."""

# The command-line option of each FERotor argument, for its errors.
FLAGS = {
    "rub_node": "--rub-node",
    "elements": "--rub",
    "probe_node": "--probe-node",
    "modes": "--modes",
    "stator_offset": "--stator-offset",
    "imbalance": "--imbalance",
    "speed": "--speed",
    **{name: "--rotor" for name in MATRICES},
}


def read_bytes(path: str) -> bytes:
    try:
        with open(path, "rb") as file:
            return file.read()
    except FileNotFoundError:
        raise UserError(f"--rotor: no such file {path!r}") from None
    except OSError as error:
        raise UserError(f"--rotor: cannot read {path!r}: {error.strerror or error}") from None


def read_npz(path: str, raw: bytes) -> dict:
    """M, K (and C, G where present) of an .npz, as float arrays; other arrays are refused."""
    import numpy as np

    try:
        with np.load(io.BytesIO(raw), allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except (OSError, ValueError, EOFError) as error:
        raise UserError(f"--rotor: {path!r} is not a readable .npz file ({error})") from None
    unknown = sorted(set(arrays) - set(MATRICES))
    missing = [name for name in ("M", "K") if name not in arrays]
    if unknown or missing:
        found = (
            f"holds {', '.join(map(repr, unknown))}" if unknown else "lacks " + ", ".join(missing)
        )
        raise UserError(
            f"--rotor: {path!r} {found}; an FE rotor file holds M and K (and optionally C, G)"
        )
    for name, value in arrays.items():
        if not np.issubdtype(value.dtype, np.number):
            raise UserError(f"--rotor: {path!r}: {name} must be numbers, got {value.dtype}")
    return arrays


def read_ross(path: str):
    """The `ross.Rotor` that `ross.Rotor.load` reads from `path` (`_ross.ross_rotor`,
    which checks the file first)."""
    from .._model._fe._ross import ross_rotor

    try:
        return ross_rotor(path)
    except ImportError:
        raise UserError(
            f"--rotor: {path!r} is a ROSS rotor file; reading it needs ROSS: "
            "pip install rotorjax[ross]"
        ) from None
    except (OSError, ValueError) as error:
        raise UserError(f"--rotor: cannot read the ROSS rotor {path!r} ({error})") from None


def rubs(args) -> list[tuple[str, int]]:
    """The rubs `--rub NAME:K` gives, (NAME, K) each, in their order (a run record's as
    JSON lists)."""
    return [(str(name), int(where)) for name, where in vars(args).get("rub") or ()]


def parameter_order(args) -> tuple[str, ...]:
    """The scalars `--set` may give this FE rotor, in the order a run name lists them: the
    one rub's (`fe_parameter_names`), or each `--rub`'s ``NAME.<field>`` then g."""
    if not rubs(args):
        return fe_parameter_names()
    order = ("delta", "kc", "mu", *(f for f in rub_fields() if f not in ("delta", "kc", "mu")))
    return (*(f"{name}.{field}" for name, _ in rubs(args) for field in order), "g")


def required(args) -> tuple[str, ...]:
    """The scalars this FE rotor cannot be built without: each rub's clearance, stiffness
    and friction (`rotorjax.Rub`'s required arguments)."""
    from .._model._elements._rub import RUB_PARAMETERS

    if not rubs(args):
        return ("delta", "kc", "mu")
    return tuple(f"{name}.{field}" for name, _ in rubs(args) for field in RUB_PARAMETERS)


def options(args, given: dict) -> dict:
    """The FERotor keyword arguments of the FE options and the scalars `given`, every
    scalar the FERotor requires present."""
    common = {
        "probe_node": vars(args).get("probe_node"),
        "modes": args.modes,
        "imbalance": _imbalance(args),
    }
    if rubs(args):
        return {**common, **_elements(args, given)}
    allowed = fe_parameter_names()
    refused = sorted(set(given) - set(allowed))
    if refused:
        raise UserError(
            f"--set/--params: {', '.join(map(repr, refused))} is not a field of an FE rotor "
            f"(--rotor); allowed: {', '.join(allowed)}"
        )
    missing = [name for name in ("delta", "kc", "mu") if name not in given]
    if args.rub_node is None or missing:
        needs = ([] if args.rub_node is not None else ["--rub-node K"]) + [
            f"--set {name}=VALUE" for name in missing
        ]
        raise UserError(f"--rotor: an FE rotor needs {' '.join(needs)} (or rubs --rub NAME:K)")
    return {
        "rub_node": args.rub_node,
        **common,
        **(
            {}
            if vars(args).get("stator_offset") is None
            else {"stator_offset": tuple(args.stator_offset)}
        ),
        **given,
    }


def _imbalance(args) -> dict:
    imbalance = {}
    for where, mass, phase in (tuple(item) for item in args.imbalance or ()):
        if where in imbalance:
            raise UserError(f"--imbalance: node {where} is given twice")
        imbalance[int(where)] = (float(mass), float(phase))
    return imbalance


def _elements(args, given: dict) -> dict:
    """``elements=(Rub(K, ..., name=NAME), ...)`` of the rubs `--rub NAME:K` with their
    scalars ``NAME.<field>`` of `given` (a flexible stator where its fields are given), and
    gravity `g`."""
    from .. import Rub, Stator
    from .._model._elements._rub import STATOR_PARAMETERS
    from .._model._params import ParameterError

    if args.rub_node is not None:
        raise UserError(
            "--rub, --rub-node: give the rubs as --rub NAME:K (repeatable) or one rub as "
            "--rub-node K, not both"
        )
    if vars(args).get("stator_offset") is not None:
        raise UserError(
            "--stator-offset: the offset of the --rub-node rub's stator; beside --rub each "
            "stator is centred on the rotor's axis"
        )
    names = [name for name, _ in rubs(args)]
    twice = sorted({name for name in names if names.count(name) > 1})
    if twice:
        raise UserError(f"--rub: the name {', '.join(twice)} is given twice; each rub's differs")
    allowed = parameter_order(args)
    refused = [name for name in given if name not in allowed]
    if refused:
        raise UserError(
            f"--set/--params: {', '.join(map(repr, refused))} is not a parameter of this FE "
            f"rotor's rubs ({', '.join(names)}); allowed: {', '.join(allowed)}"
        )
    missing = [f"--set {name}=VALUE" for name in required(args) if name not in given]
    if missing:
        raise UserError(f"--rub: the rubs need {' '.join(missing)}")
    elements = []
    for name, where in rubs(args):
        own = {f: given[f"{name}.{f}"] for f in rub_fields() if f"{name}.{f}" in given}
        stator = {f.removeprefix("stator_"): own[f] for f in STATOR_PARAMETERS if f in own}
        needs = [f"{name}.{f}" for f in ("stator_mass", "stator_kx", "stator_ky")]
        if stator and not {"mass", "kx", "ky"} <= set(stator):
            raise UserError(
                f"--set: a flexible stator of rub {name} needs {', '.join(needs)} (its "
                f"damping {name}.stator_cx, {name}.stator_cy optional); got "
                f"{', '.join(f'{name}.stator_{f}' for f in stator)}"
            )
        try:
            flexible = Stator(**stator) if stator else None
            elements.append(
                Rub(where, own["delta"], own["kc"], own["mu"], stator=flexible, name=name)
            )
        except ParameterError as error:
            raise UserError(f"--set {name}.{error.name}: {error}") from None
    return {"elements": tuple(elements), **({"g": given["g"]} if "g" in given else {})}


def controls(args, rotor) -> dict[str, str]:
    """The controls of the FE rotor `rotor` as the command line names them, each to the
    library's name (`model.controls`): the same, but for a rotor of one `--rub NAME:K`,
    whose parameters the library names by their fields alone (kc) and the command line
    ``NAME.kc`` (an unbalance's, ``imbalance_<node>.m_e``, keep their names)."""
    from .._model._rigid import as_model

    library = as_model(one_member(rotor)).controls
    if len(rubs(args)) != 1:
        return {name: name for name in library}
    prefix = rubs(args)[0][0]
    unprefixed = ("speed_ratio", "speed", "g")
    # A name with a dot is already qualified (an unbalance's "imbalance_<node>.m_e").
    return {
        (name if name in unprefixed or "." in name else f"{prefix}.{name}"): name
        for name in library
    }


def library_control(args, rotor, flag: str, name: str) -> str:
    """The library's name of the control `name` of the command line (`controls`); a
    `UserError` naming `flag` and listing the rotor's controls where it has none such."""
    known = controls(args, rotor)
    if name not in known:
        raise UserError(f"{flag}: this FE rotor's controls are {', '.join(known)}; got {name!r}")
    return known[name]


def library_fit(args, rotor, fit: tuple[str, ...]) -> tuple[str, ...]:
    """The library's names (`library_control`) of the names `identify --fit` gives for
    this FE rotor: its parameters that `identify` fits, and its nuisances
    (`model.nuisances`: imbalance_phase, probe_offset); a `UserError` listing them for
    any other name."""
    from .._model._rigid import as_model

    model = as_model(one_member(rotor))
    fitted = {
        name: library
        for name, library in controls(args, rotor).items()
        if library in model.parameters and model.parameters[library].fit
    }
    known = {**fitted, **{name: name for name in model.nuisances}}
    unknown = [name for name in fit if name not in known]
    if unknown:
        raise UserError(
            f"--fit: {', '.join(map(repr, unknown))} is not a parameter this FE rotor's fit "
            f"varies; one of {', '.join(known)}"
        )
    return tuple(known[name] for name in fit)


def fe_rotor(args, given: dict, speeds=None):
    """The `FERotor` of `--rotor FILE` with the FE options and the scalars `given` (SI);
    sets ``args.rotor_sha256`` to the file's SHA-256, refusing a file that differs from
    the one a repeated run's record names. `speeds`: the member speeds (rad/s) of a sweep
    of the speed; a ROSS rotor whose bearings depend on speed is then the stack of its
    FERotors at those speeds (`FERotor.stack`), each member's bearings at its own speed."""
    from .. import FERotor
    from .._model._params import ParameterError

    path = args.rotor
    suffix = Path(path).suffix.lower()
    if suffix not in (".npz", ".toml"):
        raise UserError(
            f"--rotor: {path!r} must be an .npz of M, K (C, G) or a ROSS rotor .toml, "
            f"got {suffix or 'no suffix'!r}"
        )
    raw = read_bytes(path)
    digest = hashlib.sha256(raw).hexdigest()
    if args.rotor_sha256 is not None and args.rotor_sha256 != digest:
        raise UserError(
            f"--rotor: {path!r} has changed since the run recorded it (sha256 {digest[:12]}..., "
            f"recorded {args.rotor_sha256[:12]}...); give --rotor {path} beside --params to run "
            "the file as it is now"
        )
    kwargs = options(args, given)
    try:
        if suffix == ".npz":
            rotor = FERotor(**read_npz(path, raw), **kwargs)
        else:
            rotor = _from_ross(args, read_ross(path), speeds, kwargs)
        # Every command that takes a rotor file integrates it from its static deflection.
        rotor.check_reference_frequency("FERotor")
    except ParameterError as error:
        flag = FLAGS.get(error.name, "--set")
        raise UserError(f"{flag}: {error}") from None
    except (TypeError, ValueError) as error:
        raise UserError(f"--rotor: {error}") from None
    # The record holds the file's absolute path, so that a repeat from elsewhere finds it.
    args.rotor, args.rotor_sha256 = str(Path(path).resolve()), digest
    return rotor


def _from_ross(args, ross_rotor, speeds, kwargs):
    """The FERotor of a ROSS rotor: its speed-dependent bearings evaluated at --speed, or,
    in a sweep of the speed (`speeds`), one FERotor per member at its own speed."""
    from .. import FERotor
    from .._model._fe._ross import speed_dependent_bearings

    varying = speed_dependent_bearings(ross_rotor)
    if varying and getattr(args, "param", None) == "speed_ratio":
        raise UserError(
            f"--param speed_ratio: the bearings {', '.join(varying)} of {args.rotor!r} depend "
            "on speed, so omega_bar, the reference of speed_ratio, does too; sweep --param "
            "speed (rad/s) instead"
        )
    if varying and speeds is not None:
        return FERotor.stack([FERotor.from_ross(ross_rotor, float(n), **kwargs) for n in speeds])
    return FERotor.from_ross(ross_rotor, args.speed, **kwargs)


def label(args) -> str:
    """A run name's rotor part: the file's stem and the FE options given."""
    parts = [Path(args.rotor).stem]
    if rubs(args):
        parts += [f"{name}-node{where}" for name, where in rubs(args)]
    else:
        parts.append(f"rub{args.rub_node}")
    if vars(args).get("probe_node") is not None:
        parts.append(f"probe{args.probe_node}")
    if args.modes is not None:
        parts.append(f"modes{args.modes}")
    for where, mass, phase in sorted(tuple(item) for item in args.imbalance or ()):
        parts.append(f"imb{where}m{short_number(mass)}p{short_number(phase)}")
    if vars(args).get("stator_offset") is not None:
        parts.append("offset" + "_".join(short_number(v) for v in args.stator_offset))
    return "_".join(parts)


def rubs_text(args, rotor) -> str:
    """The rotor's rubs in words: ``rub at node 1``, or ``rubs seal_1 at node 1, ...``."""
    if not rubs(args):
        return f"rub at node {rotor.rub_node}"
    return "rubs " + ", ".join(f"{name} at node {where}" for name, where in rubs(args))


def one_member(rotor):
    """`rotor`, or a stack's first member (its sizes, nodes and CLI-given scalars are every
    member's)."""
    if rotor.member_count is None:
        return rotor
    import jax

    return jax.tree.map(lambda a: a[0], rotor)


def values(args, rotor) -> dict[str, float]:
    """The rotor's scalars for params.json, named as `--set` names them (`controls`); a
    stack's (bearings that depend on speed) are every member's alike."""
    from .._model._rigid import as_model

    model = as_model(one_member(rotor))
    names = {k: v for k, v in controls(args, rotor).items() if v not in ("speed_ratio", "speed")}
    return {name: float(model.parameter(library)) for name, library in names.items()}


def describe(args, rotor) -> dict:
    """The FE rotor's entry of params.json: its file, the file's SHA-256, its size, its
    options and its reference speed."""
    import jax

    stacked = rotor.member_count is not None
    # A stack (bearings that depend on speed): each member's reference speed.
    omega_bar = (
        [float(w) for w in jax.vmap(lambda member: member.omega_bar)(rotor)]
        if stacked
        else float(rotor.omega_bar)
    )
    rotor = one_member(rotor)
    return {
        "file": args.rotor,
        "sha256": args.rotor_sha256,
        "nodes": int(rotor.nodes),
        "dofs": int(rotor.M.shape[0]),
        "rub_node": rotor.rub_node,
        **({"rubs": [{"name": n, "node": k} for n, k in rubs(args)]} if rubs(args) else {}),
        "probe_node": rotor.probe_node,
        "modes": rotor.modes,
        "imbalance": [list(item) for item in sorted(tuple(i) for i in args.imbalance or ())],
        "stator_offset": [float(v) for v in rotor.stator_offset],
        "omega_bar": omega_bar,
    }
