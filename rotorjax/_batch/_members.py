"""A sweep's members: what `rotorjax.sweep` checks and builds before its chunks run.

The controls and their values, each member's model, speed and start, the argument checks,
the cost ordering's switch, and the host-side handling of member batches (take one member,
split the leaves members share from those they vary, carry a follow sweep's state).
"""

from typing import NamedTuple

import equinox as eqx
import jax
import numpy as np

from .._integrate._settings import Integration
from .._integrate._solve import Response, Window, check_initial_states
from .._model._contact import AbstractContact
from .._model._interface import AbstractModel
from .._model._misc import check_int, check_speed_choice
from .._model._rigid import each_member, each_omega_bar
from .._results import RESULTS

# Cost ordering (`sweep(balance=...)`): revolutions of the short solve that measures each
# member's cost, and the members and chunks a sweep needs before the default turns it on.
BALANCE_REVOLUTIONS = 20
_BALANCE_MIN_MEMBERS = 1024
_BALANCE_MIN_CHUNKS = 4


class Members(NamedTuple):
    """A sweep's static settings, the same for every member: the integration (its
    tolerances Python floats, so compile-time constants of the chunk kernels), the
    revolutions integrated and kept, and the waveform samples per revolution behind the
    spectra (0: no spectra)."""

    settings: Integration
    revolutions: int
    keep: int
    spectra: int = 0

    def window(self, revolutions=None, keep=None) -> Window:
        """The members' `Window` (`revolutions`, `keep`: another length, for the cost
        ordering's short solve)."""
        revolutions = self.revolutions if revolutions is None else revolutions
        keep = self.keep if keep is None else keep
        return Window(revolutions, keep, max(self.spectra, 1))


def check_sweep_control(caller: str, name, model: AbstractModel) -> None:
    """`name` must be a control a sweep of `model` varies (`model.controls`: the speed and
    its named parameters; a stack of models, one per member, its speed only), which the
    refusal lists."""
    kind = type(model.public).__name__
    count = model.member_count
    if count is not None and name != "speed":
        raise ValueError(
            f"{caller}: a stacked {kind} ({count} members, one model each) sweeps 'speed' "
            f"only, one value per member; got {name!r}"
        )
    if name not in model.controls:
        others = [c for c in model.controls if c not in ("speed_ratio", "speed")]
        raise ValueError(
            f"{caller}: name must be one of the controls of this {kind}: it sweeps "
            f"speed_ratio, speed or one of its scalar fields {', '.join(others)}; got {name!r}"
        )


def _stacked_members(model: AbstractModel, names, values):
    """The members of a model already batched, one model per member (`FERotor.stack`):
    the model itself, whose members run at the values of the one control, the speed."""
    count = model.member_count
    kind = type(model.public).__name__
    if tuple(names) != ("speed",):
        raise ValueError(
            f"sweep: a stacked {kind} ({count} members, one model each) sweeps 'speed' only, "
            f"one value per member; got {', '.join(map(repr, names))}"
        )
    if values.shape[0] != count:
        raise ValueError(
            f"sweep: a stacked {kind} has {count} members but {values.shape[0]} values of "
            "'speed' were given; give one speed per member"
        )
    return jax.tree.map(np.asarray, model)


def member_models(model: AbstractModel, names, values) -> AbstractModel:
    """Every member's model: `model`'s leaves broadcast to the members (a view: a chunk
    takes its members' copies), each control in `names` set to its column of `values`
    (shape (B,) for one control, (B, len(names)) for several) by `model.with_control`,
    which validates the column, naming the parameter and its range. A stack of models
    (`member_count`) is its own members."""
    names = (names,) if isinstance(names, str) else tuple(names)
    values = np.asarray(values).reshape(-1, len(names))
    if model.member_count is not None:
        return _stacked_members(model, names, values)
    batched = jax.tree.map(
        lambda a: np.broadcast_to(np.asarray(a), (values.shape[0],) + np.shape(a)), model
    )
    for i, name in enumerate(names):
        check_sweep_control("sweep", name, model)
        if name not in ("speed_ratio", "speed"):
            batched = batched.with_control(name, values[:, i].astype(np.float64))
    return batched


def member_speeds(members: AbstractModel, names, values, speed_ratio, speed, base) -> np.ndarray:
    """The members' shaft speeds (rad/s) from the speed control among `names` or from
    `speed_ratio`/`speed`; `base`, the unbatched model they were made from, is asked
    whether its `omega_bar` is defined where a speed ratio needs it."""
    names = (names,) if isinstance(names, str) else tuple(names)
    if "speed_ratio" in names or speed_ratio is not None:
        base.check_reference_frequency("sweep")
    values = np.asarray(values).reshape(-1, len(names))

    def omega_bar():  # only for a speed ratio: an FERotor's is an eigenproblem
        return np.asarray(each_omega_bar(members, (values.shape[0],)))

    speed_names = [i for i, name in enumerate(names) if name in ("speed_ratio", "speed")]
    if len(speed_names) > 1:
        raise ValueError("sweep: at most one of the controls may be the speed")
    if speed_names:
        i = speed_names[0]
        if speed_ratio is not None or speed is not None:
            raise TypeError(f"sweep: a control is {names[i]!r}; do not pass speed_ratio or speed")
        column = values[:, i]
        speeds = column * omega_bar() if names[i] == "speed_ratio" else column.copy()
    else:
        check_speed_choice("sweep", speed_ratio, speed)
        if speed is None:
            speeds = float(speed_ratio) * omega_bar()
        else:
            speeds = np.full(values.shape[0], float(speed))
    if not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ValueError(f"sweep: shaft speeds must be finite and > 0, got {speeds}")
    return speeds


def initial_states(members: AbstractModel, x0, contact: AbstractContact, speeds=None):
    """Initial state of each member, shape (B, state size), and which members have one
    (False only for `x0="equilibrium"` where no equilibrium was found: those start from
    their default start, and are reported failed with code 4 after the run). `x0`: None
    (each member's `initial_state`), "equilibrium" (each one's `equilibrium_solve`), or a
    state of the model, or one per member. `speeds`: each member's shaft speed (rad/s), at
    which its equilibrium is solved."""
    size, text = members.state_size, members.state_text
    batch = np.shape(jax.tree.leaves(members)[0])[0]
    if x0 is None:
        states = np.asarray(each_member(members, (batch,), lambda m: m.initial_state()))
        bad = ~np.isfinite(states).all(axis=1)
        if np.any(bad):
            first = tree_take(members, int(np.argmax(bad)))
            raise ValueError(
                f"sweep: {int(bad.sum())} of {batch} members have no default start; the "
                f"first: {first.undefined_start_message('sweep')}"
            )
        return states, np.ones(batch, bool)
    if isinstance(x0, str):
        if x0 != "equilibrium":
            raise ValueError(f"sweep: x0 must be None, 'equilibrium' or a state {text}, got {x0!r}")
        if speeds is None:
            states, ok = jax.vmap(lambda m: m.equilibrium_solve(contact)[:2])(members)
        else:
            states, ok = jax.vmap(lambda m, n: m.equilibrium_solve(contact, n)[:2])(
                members, np.asarray(speeds, dtype=np.float64)
            )
        states, ok = np.asarray(states), np.asarray(ok)
        # A member with no equilibrium runs from its default start (a valid start, so
        # the batch compiles and runs as one) and is marked failed afterwards.
        fallback = np.asarray(each_member(members, (batch,), lambda m: m.initial_state()))
        fallback = np.where(np.isfinite(fallback), fallback, 0.0)
        found = ok & np.all(np.isfinite(states), axis=1)
        return np.where(found[:, None], states, fallback), found
    x0 = np.asarray(x0, dtype=np.float64)
    if x0.shape not in ((size,), (batch, size)):
        raise ValueError(
            f"sweep: x0 must be a state {text} of shape ({size},) or one per value, shape "
            f"({batch}, {size}); got shape {x0.shape}"
        )
    if not np.all(np.isfinite(x0)):
        raise ValueError("sweep: x0 must be finite")
    return np.array(np.broadcast_to(x0, (batch, size))), np.ones(batch, bool)


def without_start(arrays: dict, started: np.ndarray) -> dict:
    """`arrays` with the members that had no initial state (`x0="equilibrium"` where none
    was found) marked failed with code 4 and their data NaN, as `simulate` does."""
    if np.all(started):
        return arrays
    out = dict(arrays)
    for key, value in arrays.items():
        value = np.asarray(value)
        mask = started.reshape(started.shape + (1,) * (value.ndim - 1))
        if key == "success":
            out[key] = value & started
        elif key == "result":
            out[key] = np.where(started, value, Response.code(RESULTS.no_equilibrium)).astype(
                value.dtype
            )
        elif np.issubdtype(value.dtype, np.floating):  # step counts are kept as they are
            out[key] = np.where(mask, value, np.nan)
    return out


def checked_counts(caller, mode, counts, lyapunov, spectra, samples_per_revolution):
    """`sweep`'s mode and counts checked: (revolutions, keep, tolerance_revolutions,
    spectra), `spectra` the waveform samples per revolution behind the spectra (0: none)."""
    revolutions, keep, tolerance_revolutions = counts
    if not isinstance(spectra, bool):
        raise TypeError(f"{caller}: spectra must be True or False, got {spectra!r}")
    if samples_per_revolution is not None and not spectra:
        raise ValueError(f"{caller}: samples_per_revolution is used only with spectra=True")
    spectra = (
        check_int(
            caller,
            "samples_per_revolution",
            32 if samples_per_revolution is None else samples_per_revolution,
            2,
        )
        if spectra
        else 0
    )
    if mode not in ("independent", "follow"):
        raise ValueError(f"{caller}: mode must be 'independent' or 'follow', got {mode!r}")
    if not isinstance(lyapunov, bool):
        raise TypeError(f"{caller}: lyapunov must be True or False, got {lyapunov!r}")
    if lyapunov and mode != "independent":
        raise ValueError(f"{caller}: lyapunov=True needs mode='independent'")
    # The forcing's fast sin/cos are accurate for |tau| < 1.6e6.
    revolutions = check_int(caller, "revolutions", revolutions, 1, 250_000)
    keep = check_int(caller, "keep", keep, 1, revolutions)
    tolerance_revolutions = check_int(
        caller, "tolerance_revolutions", tolerance_revolutions, 0, keep
    )
    if lyapunov and keep == revolutions:
        raise ValueError(
            f"{caller}: with lyapunov=True keep must be < revolutions (the transient's "
            f"revolutions - keep are integrated first), got keep = revolutions = {keep}"
        )
    return revolutions, keep, tolerance_revolutions, spectra


def sweep_members(caller, model: AbstractModel, controls, mode, choice, x0, contact):
    """The flat members of a sweep of `model`: the control values (in follow mode both
    branches, ascending then descending), the result shape, and the members' (models,
    speeds, initial states, whether each has a start)."""
    names, values, grid = controls
    stacked = model.member_count is not None
    if stacked and mode != "independent":
        raise ValueError(
            "sweep: a stacked model (one model per member) needs mode='independent'; follow "
            "mode reorders the values"
        )
    if mode == "follow":
        if x0 is not None and not isinstance(x0, str) and np.ndim(x0) != 1:
            raise ValueError("sweep: in follow mode x0 is one state, shape (state size,)")
        values = np.concatenate([np.sort(values), np.sort(values)[::-1]])
    # Flat members: (B, len(names)) columns of control values.
    if grid:
        mesh_values = np.meshgrid(*values, indexing="ij")
        flat = np.stack([v.ravel() for v in mesh_values], axis=-1)
        shape = mesh_values[0].shape
    else:
        flat = values[:, None]
        shape = values.shape
    members = member_models(model, names, flat)
    speeds = member_speeds(members, names, flat, *choice, base=model)
    size = model.state_size
    x0s, started = initial_states(
        members, x0.reshape(-1, size) if is_state_grid(x0, shape, size) else x0, contact, speeds
    )
    check_initial_states(members, x0s, caller)
    return values, shape, (members, speeds, x0s, started)


def members_max_steps(members, speeds) -> int:
    """The default step budget per revolution of a sweep (`max_steps=None`): the largest
    of its members' `AbstractModel.default_max_steps` over all of `speeds`, asked of the
    members where a varied leaf (kc, a stator's stiffness, ...) is lowest or highest, the
    extremes that bound a budget monotone in each."""
    leaves = [np.asarray(a) for a in jax.tree_util.tree_leaves(members)]
    rows = {0}
    for a in leaves:
        if a.ndim == 1 and a.size == speeds.size and np.ptp(a) > 0:
            rows.update((int(np.argmin(a)), int(np.argmax(a))))
    return max(tree_take(members, i).default_max_steps(speeds) for i in sorted(rows))


def use_balance(caller, balance, mode, members: int, chunk_size: int) -> bool:
    """Whether to run the members in the order of their cost (`sweep(balance=...)`)."""
    if balance is not None and not isinstance(balance, bool):
        raise TypeError(f"{caller}: balance must be True, False or None, got {balance!r}")
    if balance and mode != "independent":
        raise ValueError(f"{caller}: balance=True needs mode='independent'")
    if balance is None:
        balance = (
            mode == "independent"
            and members >= _BALANCE_MIN_MEMBERS
            and members >= _BALANCE_MIN_CHUNKS * chunk_size
        )
    return balance


def is_state_grid(x0, shape, size: int = 4) -> bool:
    return (
        x0 is not None
        and not isinstance(x0, str)
        and len(shape) > 1
        and np.shape(x0) == tuple(shape) + (size,)
    )


def controls(caller: str, name, values, mode: str, model: AbstractModel):
    """`(names, values, grid)`: the controls as a tuple, their values (one 1-D array, or a
    tuple of two for a grid) and whether it is a grid; validated (each a control of
    `model`, `check_sweep_control`)."""

    def axis(control, v):
        v = np.asarray(v, dtype=np.float64)
        if v.ndim != 1 or v.size == 0 or not np.all(np.isfinite(v)):
            raise ValueError(
                f"{caller}: the values of {control!r} must be a non-empty 1-D array of finite "
                f"numbers, got {v}"
            )
        return v

    if isinstance(name, dict):
        if values is not None:
            raise TypeError(f"{caller}: a grid's values are the dict's; pass no values")
        if len(name) != 2:
            raise ValueError(
                f"{caller}: a grid takes two controls, e.g. {{'speed_ratio': v1, 'kxx/kyy': "
                f"v2}}; got {len(name)}"
            )
        if mode != "independent":
            raise ValueError(f"{caller}: a two-parameter grid needs mode='independent'")
        names = tuple(name)
        for n in names:
            check_sweep_control(caller, n, model)
        return names, tuple(axis(n, v) for n, v in name.items()), True
    check_sweep_control(caller, name, model)
    if values is None:
        raise TypeError(f"{caller}: give the control's values")
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError(
            f"sweep: values must be a non-empty 1-D array of finite numbers, got {values}"
        )
    return (name,), values, False


def refuse_traced(caller: str, params, values) -> None:
    """A clear `TypeError` when `params` or `values` are traced (`jax.grad`, `jax.jvp`,
    `jax.jit` of a sweep): a sweep runs its chunks from the host (stores, devices,
    progress), so it is not a differentiable path."""
    leaves = jax.tree.leaves((params, values))
    if any(isinstance(leaf, jax.core.Tracer) for leaf in leaves):
        raise TypeError(
            f"{caller}: a sweep is not differentiable or jittable (it runs its chunks from the "
            "host, with its store and devices); differentiate rotorjax.simulate, or "
            "jax.vmap of it over the members, instead"
        )


def shared_leaves(members):
    """`(varying, shared)`: a batch of members split into the leaves that differ between
    members (leading member axis kept) and the arrays every member has alike (the member
    axis dropped), so that a chunk vmaps over the first only (`eqx.combine` joins them). A
    model's matrices, equal in every member of a sweep of its speed or a parameter, are
    then one matrix in the batch, not one per member. Scalar leaves stay per member (a
    shared scalar saves nothing, and the paper's rotor's members, all scalars, compile as
    one batched kernel); a batch of one member stays whole."""

    def varies(a):
        a = np.asarray(a)
        return a.ndim < 2 or a.shape[0] < 2 or not bool(np.all(a == a[:1]))

    varying, shared = eqx.partition(members, jax.tree.map(varies, members))
    return varying, jax.tree.map(lambda a: np.asarray(a)[0], shared)


def tree_take(tree, index):
    return jax.tree.map(lambda a: a[index], tree)


def follow_carry(arrays: dict, start: np.ndarray) -> np.ndarray:
    """The state the member after a chunk starts from (the last successful member's final
    state on each branch, else the chunk's start)."""
    carry = np.array(start)
    for j in range(arrays["success"].shape[1]):
        ok = arrays["success"][:, j]
        carry = np.where(ok[:, None], arrays["final_state"][:, j], carry)
    return carry
