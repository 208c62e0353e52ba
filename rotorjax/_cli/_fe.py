"""An FE rotor on the command line: `--rotor FILE` (an .npz of M, K, C, G, or a ROSS rotor
.toml) with `--rub-node`, `--probe-node`, `--modes`, `--imbalance` and the contact scalars
of `--set`, built into a `rotorjax.FERotor`.

The file's SHA-256 goes into the run record: repeating a run from its run.json refuses a
rotor file that has changed since (`--rotor FILE` given beside `--params` runs the file as
it is now)."""

import hashlib
import io
from pathlib import Path

from ._args import UserError, fe_parameter_names, short_number

MATRICES = ("M", "K", "C", "G")
"""The arrays an FE rotor's .npz may hold (M and K required)."""

# The command-line option of each FERotor argument, for its errors.
FLAGS = {
    "rub_node": "--rub-node",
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


def options(args, given: dict) -> dict:
    """The FERotor keyword arguments of the FE options and the scalars `given`, every
    scalar the FERotor requires present."""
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
        raise UserError(f"--rotor: an FE rotor needs {' '.join(needs)}")
    imbalance = {}
    for where, mass, phase in (tuple(item) for item in args.imbalance or ()):
        if where in imbalance:
            raise UserError(f"--imbalance: node {where} is given twice")
        imbalance[int(where)] = (float(mass), float(phase))
    return {
        "rub_node": args.rub_node,
        "probe_node": vars(args).get("probe_node"),
        "modes": args.modes,
        "imbalance": imbalance,
        **(
            {}
            if vars(args).get("stator_offset") is None
            else {"stator_offset": tuple(args.stator_offset)}
        ),
        **given,
    }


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
    parts = [Path(args.rotor).stem, f"rub{args.rub_node}"]
    if vars(args).get("probe_node") is not None:
        parts.append(f"probe{args.probe_node}")
    if args.modes is not None:
        parts.append(f"modes{args.modes}")
    for where, mass, phase in sorted(tuple(item) for item in args.imbalance or ()):
        parts.append(f"imb{where}m{short_number(mass)}p{short_number(phase)}")
    if vars(args).get("stator_offset") is not None:
        parts.append("offset" + "_".join(short_number(v) for v in args.stator_offset))
    return "_".join(parts)


def one_member(rotor):
    """`rotor`, or a stack's first member (its sizes, nodes and CLI-given scalars are every
    member's)."""
    if rotor.member_count is None:
        return rotor
    import jax

    return jax.tree.map(lambda a: a[0], rotor)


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
        "probe_node": rotor.probe_node,
        "modes": rotor.modes,
        "imbalance": [list(item) for item in sorted(tuple(i) for i in args.imbalance or ())],
        "stator_offset": [float(v) for v in rotor.stator_offset],
        "omega_bar": omega_bar,
    }
