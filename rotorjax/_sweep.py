r"""Parameter sweeps and bifurcation data: many solves of Eqs. (12)-(13) at once.

A sweep member is the solve behind `simulate` with its kept leg cut into one solve per
revolution (`rotorjax._solve._solve_by_revolution`: under `vmap` a long kept leg would copy
its whole sample buffer at every step), so its Poincaré points are step end points as
`simulate`'s are; the members of a chunk are one `jax.vmap` of that solve, and the chunk is
split across devices with `jax.shard_map`. Large sweeps order their members by cost first
(`balance`), so that a chunk does not run its cheap members at the cost of its dearest.

**Using every core of a CPU.** JAX gives a CPU one device unless told otherwise, and one
device runs on one core. Set
`XLA_FLAGS=--xla_force_host_platform_device_count=N` (N = number of cores) in the
environment *before Python imports jax*; a sweep then spreads its members over the N
devices. The `rotorjax` command line and `benchmarks/` set this themselves when it is not
set.

**Several GPUs, several hosts.** On a multi-GPU node every GPU is a device and a sweep
uses them all. For several hosts, call `jax.distributed.initialize()` on each host
(arguments `coordinator_address`, `num_processes`, `process_id`, or none under SLURM or
Open MPI), then run the same `rotorjax.sweep(...)` call on every host: the mesh spans
all global devices, each host computes the members on its own devices, results are
gathered on every host, and only process 0 writes the `store` (put it on a file system
all hosts see, so that a resumed run on any host finds it). On CPUs, select gloo
collectives first: `jax.config.update("jax_cpu_collectives_implementation", "gloo")`
(tests/test_distributed.py runs two processes on localhost so). Under SLURM, `srun` one
task per node or GPU and call `jax.distributed.initialize()` with no arguments. Every
process takes part in every chunk; a job killed mid-way leaves the finished chunks in the
store, and the resubmitted job recomputes the others.

**Two-parameter grids and exponents.** `sweep(params, {a: v1, b: v2}, ...)` flattens the
outer product row-major into members (chunks, store and sharding as for one control) and
reshapes every result to `(n1, n2, ...)`. `lyapunov=True` replaces each member's solve by
`rotorjax.lyapunov`'s computation (`_lyapunov._exponents`: the transient, then one
tangent vector carried through `keep` one-revolution solves), vmapped the same way.
"""

import dataclasses
import hashlib
import os
import re
import warnings
from pathlib import Path
from typing import Literal, NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from ._analysis import classify_members
from ._contact import AbstractContact, HardContact
from ._custom_types import Array, Bool, Float, Int
from ._lyapunov import _REASONS as _LYAPUNOV_REASONS
from ._lyapunov import Plan, _exponents
from ._misc import (
    PARAM_FIELDS,
    apply_control,
    check_control,
    check_int,
    check_speed_choice,
    equilibrium_solve,
    static_state,
)
from ._params import RotorParams
from ._solve import _REASONS as _SOLVE_REASONS
from ._solve import (
    NO_EQUILIBRIUM,
    _reason,
    Window,
    _solve,
    _solve_by_revolution,
    check_initial_state,
    divergence_bound,
    member_settings,
)
from ._settings import Integration, integration
from ._spectrum import _full_amplitude
from ._store import SweepStore, check_writable, estimate_bytes
from ._tsit5 import UnrolledTsit5

_DEFAULT_CHUNK = 256
_LANES = 8
# Cost ordering (`sweep(balance=...)`): revolutions of the short solve that measures each
# member's cost, and the members and chunks a sweep needs before the default turns it on.
_BALANCE_REVOLUTIONS = 20
_BALANCE_MIN_MEMBERS = 1024
_BALANCE_MIN_CHUNKS = 4
# Stored per member; `poincare` and `final_state` also carry the keep and state axes.
_MEMBER_ARRAYS = (
    "poincare",
    "final_state",
    "success",
    "result",
    "num_steps",
    "num_rejected",
    "max_radius",
)
_EXPONENT_ARRAYS = ("lyapunov", "lyapunov_stderr", "lyapunov_tolerance_error")
# Waveform samples of the extra revolution after the end that measures the largest radius.
_RADIUS_SAMPLES = 64
# A member's failure codes: a solve's (0-3), then an exponent's (lyapunov=True), shifted.
_REASONS = _SOLVE_REASONS + _LYAPUNOV_REASONS[1:]
_LYAPUNOV_CODE_OFFSET = len(_SOLVE_REASONS) - 1


class Sweep(eqx.Module):
    r"""The Poincaré return points of every member of a sweep (and, with `lyapunov=True`,
    the largest Lyapunov exponent of each).

    Members are indexed by the leading axes: `batch` for one control, the grid axes
    `(n1, n2)` for two (`shape`). In `mode="independent"` member `i` is `values[i]`; in
    `mode="follow"` the first half of the members is the upward continuation (values
    ascending) and the second half the downward one (descending), told apart by
    `direction`.

    **Fields:**

    - `name`: the control parameter, or the two of a grid (a tuple); `values`: its value for
      each member, shape `(B,)`, or for a grid the two axes' values (a tuple of 1-D arrays;
      member `[i, j]` has `values[0][i]`, `values[1][j]`).
    - `params`: the `RotorParams` of each member (every field of shape `shape`).
    - `speed`: shaft speed $n$ of each member (rad/s).
    - `direction`: `0` for independent members, `+1` upward, `-1` downward continuation.
    - `poincare`: states at $\tau = 2\pi k$, $k = $ `revolutions - keep, ..., revolutions - 1`,
      shape `shape + (keep, 4)`; NaN for failed members.
    - `final_state`: each member's state at $\tau = 2\pi\,$`revolutions`, shape `shape + (4,)`.
    - `success`, `result`: per member, whether its solve succeeded and the failure code
      (`reason` gives words).
    - `num_steps`, `num_rejected`: integrator steps (accepted and rejected) and rejected
      steps of each member; -1 with `lyapunov=True` (the tangent propagation's solves are
      not counted).
    - `max_radius`: the largest $r = \sqrt{u_x^2 + u_y^2}$ (m) over one more revolution
      after the end, sampled 64 times: below `params.delta`, a period-1 member touches
      nothing (`"no contact"`); NaN for failed members.
    - `lyapunov`, `lyapunov_stderr`, `lyapunov_tolerance_error`: with `lyapunov=True`, the
      largest exponent per revolution over the `keep` kept revolutions (the same
      computation as `rotorjax.lyapunov(member, revolutions=revolutions, transient=revolutions
      - keep, tolerance_revolutions=...)`), its batch-means standard error and its tolerance
      error; None otherwise.
    - `revolutions`, `mode`: as passed to `sweep`.
    - `order`, `spectrum`: with `sweep(..., spectra=True)`, the full-spectrum orders
      (ascending, < 0 backward whirl), shape `(bins,)`, and each member's whirl amplitude
      (m) at them over its kept revolutions, shape `(B, bins)` (NaN for failed members);
      otherwise None.
    - `solver`, `rtol`, `atol`, `max_steps`: the integrator settings of every member (the
      solver's repr, tolerances, step budget per revolution).
    - `contact`: the contact law every member was integrated with (the `contact` passed to
      `sweep`); saved with the sweep by `rotorjax.save`.
    """

    name: str | tuple[str, ...] = eqx.field(static=True)
    values: Float[Array, " batch"] | tuple
    params: RotorParams
    speed: Float[Array, " batch"]
    direction: Int[Array, " batch"]
    poincare: Float[Array, "batch keep 4"]
    final_state: Float[Array, "batch 4"]
    success: Bool[Array, " batch"]
    result: Int[Array, " batch"]
    num_steps: Int[Array, " batch"]
    num_rejected: Int[Array, " batch"]
    revolutions: int = eqx.field(static=True)
    mode: str = eqx.field(static=True)
    max_radius: Float[Array, " batch"] | None = None
    lyapunov: Float[Array, " batch"] | None = None
    lyapunov_stderr: Float[Array, " batch"] | None = None
    lyapunov_tolerance_error: Float[Array, " batch"] | None = None
    order: Float[Array, " bins"] | None = None
    spectrum: Float[Array, "batch bins"] | None = None
    solver: str | None = eqx.field(static=True, default=None)
    rtol: float | None = eqx.field(static=True, default=None)
    atol: float | None = eqx.field(static=True, default=None)
    max_steps: int | None = eqx.field(static=True, default=None)
    contact: AbstractContact | None = None

    @property
    def shape(self) -> tuple[int, ...]:
        """The members' shape: `(B,)` for one control, `(n1, n2)` for a grid."""
        return tuple(np.shape(self.success))

    @property
    def speed_ratio(self) -> Float[Array, " batch"]:
        r"""$n / \bar\omega_n$ of each member."""
        return self.speed / self.params.omega_bar

    @property
    def reason(self) -> list[str]:
        """Why each member failed, in words ("success" for those that did not), in the
        members' order (row-major for a grid)."""
        bounds = np.broadcast_to(np.asarray(divergence_bound(self.params)), self.shape).ravel()
        return [
            _reason(int(c), b) if c < len(_SOLVE_REASONS) else _REASONS[int(c)]
            for c, b in zip(np.asarray(self.result).ravel(), bounds)
        ]

    @property
    def classification(self) -> np.ndarray:
        """Each member's verdict (a string array of `shape`): `"P<k>"`, `"quasiperiodic"`,
        `"chaotic"`, `"unresolved"`, `"no contact"` or `"failed"`, with the defaults of
        `rotorjax.classify` (`rotorjax.classify_sweep` takes other tolerances). Without
        exponents (`lyapunov=False`) an aperiodic member is `"unresolved"`."""
        return classify_members(self)

    def _describe_member(self, flat: int) -> str:
        if isinstance(self.name, tuple):
            index = np.unravel_index(flat, self.shape)
            return ", ".join(
                f"{n} = {float(v[i]):g}" for n, v, i in zip(self.name, self.values, index)
            )
        return f"{self.name} = {float(np.asarray(self.values)[flat]):g}"

    def check(self) -> "Sweep":
        """Raise `RuntimeError` naming the failed members and the first reason if any
        member failed; else return self."""
        ok = np.asarray(self.success).ravel()
        if not np.all(ok):
            bad = np.flatnonzero(~ok)
            first = int(bad[0])
            raise RuntimeError(
                f"rotorjax: {bad.size} of {ok.size} sweep members failed, first #{first} "
                f"({self._describe_member(first)}): {self.reason[first]}"
            )
        return self

    def to_xarray(self):
        """This result as a labelled `xarray.Dataset`: named dimensions, coordinates,
        units, the parameters as attributes (see `rotorjax.save`, which writes it)."""
        from ._io import to_xarray

        return to_xarray(self)


def use_cpu_cores(count: int | None = None) -> int:
    """Give JAX one CPU device per core, so that a sweep on a CPU runs on every core.

    Sets JAX's `jax_num_cpu_devices` option to `count` (on a jax too old to have it, the
    environment variable `XLA_FLAGS=--xla_force_host_platform_device_count=count`). It
    must run before JAX's first computation (importing rotorjax is fine, computing is
    not); setting the variable in the shell does the same.

    **Arguments:**

    - `count`: devices wanted; default `os.cpu_count()`.

    **Returns:** the number of CPU devices JAX will have.

    **Raises:** `RuntimeError` when JAX has already started with a different count.
    """
    if count is None:
        count = os.cpu_count() or 1
    else:
        count = check_int("use_cpu_cores", "count", count)
    if hasattr(jax.config, "jax_num_cpu_devices"):
        try:
            jax.config.update("jax_num_cpu_devices", count)
        except RuntimeError:  # JAX's backends are already initialised
            have = len(jax.devices("cpu"))
            if have != count:
                raise RuntimeError(
                    f"rotorjax.use_cpu_cores: JAX already runs with {have} CPU device(s); "
                    "call this before the first JAX computation"
                ) from None
            return have
        return count
    # Older jax: the XLA flag, read when the CPU backend starts.
    flags = os.environ.get("XLA_FLAGS", "")
    match = re.search(r"--xla_force_host_platform_device_count=(\d+)", flags)
    if match:
        flags = flags.replace(match.group(0), "")
    os.environ["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={count}".strip()
    return count


def _member_params(params: RotorParams, names, values) -> RotorParams:
    """Every member's parameters: `params` with each control in `names` set to its column
    of `values` (shape (B,) for one control, (B, len(names)) for several)."""
    names = (names,) if isinstance(names, str) else tuple(names)
    values = np.asarray(values).reshape(-1, len(names))
    batched = RotorParams(
        **{f: np.full(values.shape[0], float(getattr(params, f))) for f in PARAM_FIELDS}
    )
    for i, name in enumerate(names):
        if name not in ("speed_ratio", "speed"):
            # RotorParams validates every member, naming the parameter.
            batched, _ = apply_control(batched, None, name, values[:, i])
    return batched


def _member_speeds(members: RotorParams, names, values, speed_ratio, speed) -> np.ndarray:
    names = (names,) if isinstance(names, str) else tuple(names)
    values = np.asarray(values).reshape(-1, len(names))
    omega_bar = np.asarray(members.omega_bar)
    speed_names = [i for i, name in enumerate(names) if name in ("speed_ratio", "speed")]
    if len(speed_names) > 1:
        raise ValueError("sweep: at most one of the controls may be the speed")
    if speed_names:
        i = speed_names[0]
        if speed_ratio is not None or speed is not None:
            raise TypeError(f"sweep: a control is {names[i]!r}; do not pass speed_ratio or speed")
        column = values[:, i]
        speeds = column * omega_bar if names[i] == "speed_ratio" else column.copy()
    else:
        check_speed_choice("sweep", speed_ratio, speed)
        if speed is None:
            speeds = float(speed_ratio) * omega_bar
        else:
            speeds = np.full(values.shape[0], float(speed))
    if not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ValueError(f"sweep: shaft speeds must be finite and > 0, got {speeds}")
    return speeds


def _initial_states(members: RotorParams, x0, contact: AbstractContact):
    """Initial state of each member, shape (B, 4), and which members have one (False only
    for `x0="equilibrium"` where no equilibrium was found: those start from the static
    deflection, and are reported failed with code 4 after the run)."""
    batch = np.shape(members.m)[0]
    if x0 is None:
        states = np.asarray(jax.vmap(static_state)(members))
        if not np.all(np.isfinite(states)):
            raise ValueError(
                "sweep: the default start, the static deflection of the linear support, is "
                f"undefined for {int((~np.isfinite(states).all(axis=1)).sum())} members (a "
                "singular stiffness matrix [[kxx, kxy], [kxy, kyy]], e.g. kxx = 0); pass x0"
            )
        return states, np.ones(batch, bool)
    if isinstance(x0, str):
        if x0 != "equilibrium":
            raise ValueError(
                f"sweep: x0 must be None, 'equilibrium' or states [ux, ux', uy, uy'], got {x0!r}"
            )
        u, ok, _ = jax.vmap(equilibrium_solve, in_axes=(0, None))(members, contact)
        ok = np.asarray(ok)
        u = np.asarray(u)
        zero = np.zeros(batch)
        states = np.stack([u[:, 0], zero, u[:, 1], zero], axis=-1)
        # A member with no equilibrium runs from the static deflection (a valid start, so
        # the batch compiles and runs as one) and is marked failed afterwards.
        fallback = np.asarray(jax.vmap(static_state)(members))
        fallback = np.where(np.isfinite(fallback), fallback, 0.0)
        found = ok & np.all(np.isfinite(states), axis=1)
        return np.where(found[:, None], states, fallback), found
    x0 = np.asarray(x0, dtype=np.float64)
    if x0.shape not in ((4,), (batch, 4)):
        raise ValueError(
            f"sweep: x0 must be a state of shape (4,) or one per value, shape ({batch}, 4); "
            f"got shape {x0.shape}"
        )
    if not np.all(np.isfinite(x0)):
        raise ValueError("sweep: x0 must be finite")
    return np.array(np.broadcast_to(x0, (batch, 4))), np.ones(batch, bool)


def _without_start(arrays: dict, started: np.ndarray) -> dict:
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
            out[key] = np.where(started, value, NO_EQUILIBRIUM).astype(value.dtype)
        elif np.issubdtype(value.dtype, np.floating):  # step counts are kept as they are
            out[key] = np.where(mask, value, np.nan)
    return out


def _describe(module) -> dict:
    out = {"type": type(module).__name__}
    for f in dataclasses.fields(module):
        value = getattr(module, f.name)
        try:
            out[f.name] = float(value)
        except (TypeError, ValueError):
            out[f.name] = repr(value)
    return out


def _tree_take(tree, index):
    return jax.tree.map(lambda a: a[index], tree)


def _shard(tree, mesh: Mesh | None, spec: P):
    """Place numpy inputs on the mesh (works with several processes, each supplying its
    addressable shards)."""
    if mesh is None:
        return tree
    sharding = NamedSharding(mesh, spec)

    def place(a):
        a = np.asarray(a)
        return jax.make_array_from_callback(a.shape, sharding, lambda index: a[index])

    return jax.tree.map(place, tree)


def _to_numpy(a) -> np.ndarray:
    if getattr(a, "is_fully_addressable", True):
        return np.asarray(a)
    from jax.experimental import multihost_utils

    return np.asarray(multihost_utils.process_allgather(a, tiled=True))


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


def _max_radius(p, n, x, settings: Integration):
    """The largest radius (m) over one revolution from `x` (at a whole revolution, so the
    forcing's phase is 0), sampled `_RADIUS_SAMPLES` times; NaN if that solve fails.
    (`_solve`, not `_solve_by_revolution`: one revolution has no long buffer to avoid, and
    the latter with 64 samples and no transient sets off an XLA simplifier warning under
    `shard_map`.)"""
    response = _solve(p, n, x, member_settings(settings), Window(1, 1, _RADIUS_SAMPLES))
    return jnp.max(jnp.hypot(response.waveform[:, 0], response.waveform[:, 2]))


def _member_outputs(response, p, n, members: Members) -> dict:
    out = dict(
        poincare=response.poincare,
        final_state=response.final_state,
        success=response.success,
        result=response.result,
        num_steps=response.num_steps,
        num_rejected=response.num_rejected,
        max_radius=_max_radius(p, n, response.final_state, members.settings),
    )
    if members.spectra:
        # The full spectrum, not the waveform, is kept: O(members x frequencies) memory.
        out["spectrum"] = _full_amplitude(response)[1]
    return out


def _shard_members(local, mesh):
    if mesh is None:
        return local
    # check_vma=False: diffrax's loops mix per-member and replicated values in the
    # branches of a cond, which the varying-axis checker rejects.
    return jax.shard_map(
        local, mesh=mesh, in_specs=P("batch"), out_specs=P("batch"), check_vma=False
    )


@eqx.filter_jit
def _independent_chunk(params, speeds, x0s, members: Members, mesh):
    # `_solve_by_revolution` chooses the derivative-free settings a sweep member needs.
    def member(p, n, x):
        response = _solve_by_revolution(p, n, x, members.settings, members.window())
        return _member_outputs(response, p, n, members)

    return _shard_members(jax.vmap(member), mesh)(params, speeds, x0s)


@eqx.filter_jit
def _lyapunov_chunk(params, speeds, x0s, members: Members, tolerance_revolutions: int, mesh):
    """Members with exponents: `rotorjax.lyapunov`'s computation (`_exponents`, one tangent
    vector), vmapped; its states at the start of every revolution of the window are the
    Poincaré points."""
    settings = dataclasses.replace(members.settings, adjoint=diffrax.ForwardMode())
    transient = members.revolutions - members.keep
    plan = Plan(transient, members.keep, 1, tolerance_revolutions)

    def member(p, n, x):
        out = _exponents(p, n, x, settings, plan)
        code = out["code"]
        success = code == 0
        nan = jnp.asarray(jnp.nan)
        final = jnp.where(success, out["final_state"], nan)
        return dict(
            poincare=jnp.where(success, out["poincare"], nan),
            final_state=final,
            success=success,
            result=jnp.where(success, 0, code + _LYAPUNOV_CODE_OFFSET),
            num_steps=jnp.asarray(-1),
            num_rejected=jnp.asarray(-1),
            max_radius=jnp.where(
                success, _max_radius(p, n, out["final_state"], members.settings), nan
            ),
            lyapunov=jnp.where(success, out["exponents"][0], nan),
            lyapunov_stderr=jnp.where(success, out["stderr"], nan),
            lyapunov_tolerance_error=jnp.where(success, out["tolerance_error"], nan),
        )

    return _shard_members(jax.vmap(member), mesh)(params, speeds, x0s)


@eqx.filter_jit
def _follow_chunk(params, speeds, starts, members: Members, mesh):
    def branch(p, n, start):
        def member(x, pn):
            response = _solve_by_revolution(pn[0], pn[1], x, members.settings, members.window())
            # A failed member hands on the state it started from, so that the rest of the
            # branch goes on from the last good attractor instead of from NaN.
            x_next = jnp.where(response.success, response.final_state, x)
            return x_next, _member_outputs(response, pn[0], pn[1], members)

        return jax.lax.scan(member, start, (p, n))

    return _shard_members(jax.vmap(branch), mesh)(params, speeds, starts)


def _progress(total: int, enabled: bool, name: str):
    from tqdm.auto import tqdm

    return tqdm(
        total=total, unit="member", desc=f"sweep {name}", disable=not enabled, smoothing=0.1
    )


def sweep(
    params: RotorParams,
    name: str | dict,
    values=None,
    *,
    speed_ratio=None,
    speed=None,
    revolutions: int,
    keep: int,
    mode: Literal["independent", "follow"] = "independent",
    x0=None,
    contact: AbstractContact = HardContact(),
    chunk_size: int | None = None,
    store=None,
    solver: diffrax.AbstractAdaptiveSolver | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-13,
    max_steps: int | None = None,
    devices=None,
    progress: bool = True,
    lyapunov: bool = False,
    tolerance_revolutions: int = 0,
    spectra: bool = False,
    samples_per_revolution: int | None = None,
    balance: bool | None = None,
) -> Sweep:
    r"""Solve Eqs. (12)-(13) for every value of one control parameter, or every point of a
    grid of two; keep the Poincaré return points (the data of a bifurcation diagram,
    Figs. 18-22) and, on request, each member's largest Lyapunov exponent (regime maps).

    **Arguments:**

    - `params`: the base `RotorParams`; every member equals it but for the control.
    - `name`: the control: `"speed_ratio"` ($n/\bar\omega_n$), `"speed"` ($n$, rad/s), any
      `RotorParams` field (`"kxy"`, `"c"`, `"mu"`, `"kc"`, ...), or one of the paper's
      ratios `"kxx/kyy"` ($k_{xx}$ = value $\cdot k_{yy}$, $k_{yy}$ fixed; Figs. 19-20) and
      `"kxy/kyy"` ($k_{xy}$ = value $\cdot k_{yy}$; Fig. 18).
    - `values`: the control values, a 1-D array.
    - **Two-parameter grids**: `name` a dict of two controls and their 1-D values,
      `sweep(params, {"speed_ratio": v1, "kxx/kyy": v2}, ...)` with no `values`: the outer
      product, member `[i, j]` at `v1[i]`, `v2[j]`; results keep the grid shape
      `(n1, n2, ...)`. Any two different controls, at most one of them the speed;
      independent mode only. Chunking, the store and the devices work on the row-major
      flattened members as for one control.
    - `speed_ratio` or `speed`: when the control is not the speed, exactly one of them sets
      the shaft speed. **`speed_ratio` holds $n/\bar\omega_n$ of each member**, so when a
      stiffness varies $\bar\omega_n$ and hence $n$ (rad/s) vary with it; **`speed` holds
      $n$ in rad/s** the same for every member.
    - `revolutions`, `keep`: revolutions integrated and Poincaré points kept, as in `simulate`.
    - `mode`: `"independent"`, each member from `x0`; or `"follow"`, sequential
      continuation: each member starts from the previous member's final state, run upward
      (values ascending) and downward (descending), so that coexisting attractors and
      hysteresis show. `x0` is the first member's start on each branch. A failed member
      hands its own start state on to the next one.
    - `x0`: None (each member's static deflection, as `simulate`), `"equilibrium"`, a state
      of shape `(4,)`, or (independent mode) one state per value, shape `(B, 4)`.
    - `contact`, `rtol`, `atol`, `max_steps`: as in `simulate` (`max_steps` is the step
      budget per revolution of each member).
    - `solver`: default `UnrolledTsit5()`, Tsit5 with its stages written out, cheaper per
      step than `diffrax.Tsit5`'s stage loop (see `rotorjax.UnrolledTsit5`; the costs are
      in `benchmarks/sweep.py`'s output and docs/benchmarks.md).
    - `chunk_size`: members solved per chunk (default 256); memory is
      O(`chunk_size` x `keep`). In follow mode, continuation steps per chunk (default 16).
    - `store`: a folder; each finished chunk is written there with the sweep's definition,
      and calling the same sweep again resumes from the first missing chunk. A store of a
      different sweep is refused (`ValueError`); corrupt chunks are recomputed.
    - `devices`: the devices to spread members over; default all of `jax.devices()`.
      Follow mode uses at most two (one per direction).
    - `progress`: show a progress bar (members done, members per second).
    - `lyapunov`: also compute each member's largest Lyapunov exponent over the `keep`
      kept revolutions, by the tangent propagation of `rotorjax.lyapunov` vmapped over the
      members (`Sweep.lyapunov`, its standard error and tolerance error); the Poincaré
      points are then the states the tangent propagation passes at every revolution.
      Independent mode only. Costs are in `benchmarks/regime_map.py`'s output.
    - `tolerance_revolutions`: with `lyapunov`, revolutions of `lyapunov`'s tolerance check
      per member (default 0: none; the check roughly adds 3.5 times its revolutions' cost).
    - `spectra`: also keep each member's full spectrum of its kept revolutions
      (`rotorjax.full_spectrum`, Hann window) in `Sweep.spectrum`, with the orders in
      `Sweep.order`: the data of a cascade plot (`rotorjax.plot.cascade_figure`). Memory
      O(members x `keep` x `samples_per_revolution`) floats; the waveforms are not kept.
    - `samples_per_revolution`: waveform samples per kept revolution behind the spectra
      (default 32: orders up to 16), only with `spectra=True`. The Poincaré points are
      the same step end points either way.
    - `balance`: run the members in the order of their cost, so that each chunk holds
      members of similar cost (a chunk is one `vmap`, which steps until its slowest
      member is done): a short solve of 20 revolutions first counts every member's steps
      (a second compilation, and 20 / `revolutions` more work), the members are sorted by
      them, and the results come back in the members' own order. Default (None): on for
      an independent sweep of at least 1024 members and 4 chunks. The store keeps the
      order (`order.npz`), so a resumed sweep places its chunks. Results equal an
      unbalanced sweep's to the integration error (chunk neighbours round differently in
      the last bit).

    **Returns:** a `Sweep`. Failed members (step budget exhausted, divergence) have
    `success=False` and NaN Poincaré points; the other members are unaffected.
    `Sweep.classification` gives each member's verdict.

    A member is the solve of `simulate(member_params, speed=member_speed, x0=...,
    revolutions=..., keep=..., solver=UnrolledTsit5())`, with the forcing's sin/cos from
    `VectorField(fast_forcing=True)`, the PID control with a rejected step across the hard
    law's kink retried to end next to the crossing (`rotorjax._controller.LandingController`;
    `simulate` keeps its steps off the kink instead, as derivatives need) and its kept leg
    solved one revolution at a time (`rotorjax._solve._solve_by_revolution`). Batched and
    scalar XLA kernels round differently now and then in the last bit; adaptive step-size decisions carry such a
    bit on, so results agree to the integration error (the README gives what was measured
    on the Fig. 4 case), not bit for bit; the same holds between
    runs on different numbers of devices. With `solver=diffrax.Tsit5(scan_kind="bounded")`
    the device count changes no bit (at a higher cost per step).
    """
    caller = "sweep"
    names, values, grid = _controls(caller, name, values, mode)
    counts = (revolutions, keep, tolerance_revolutions)
    revolutions, keep, tolerance_revolutions, spectra = _checked_counts(
        caller, mode, counts, lyapunov, spectra, samples_per_revolution
    )
    settings = integration(
        caller,
        contact=contact,
        solver=UnrolledTsit5() if solver is None else solver,
        rtol=rtol,
        atol=atol,
        max_steps=max_steps,
        traced=False,
    )
    static = Members(settings, revolutions, keep, spectra)
    default_chunk = _DEFAULT_CHUNK if mode == "independent" else 16
    chunk_size = check_int(
        caller, "chunk_size", default_chunk if chunk_size is None else chunk_size
    )
    if jnp.ndim(params.m) != 0:
        raise ValueError("sweep: params must be one parameter set (scalar fields), not a batch")
    values, shape, (members, speeds, x0s, started) = _members(
        caller, params, (names, values, grid), mode, (speed_ratio, speed), x0, contact
    )
    definition = _definition(
        params, (names, values, grid), (speed_ratio, speed), mode, x0, static, chunk_size
    )
    balance = _balance(caller, balance, mode, speeds.size, chunk_size)
    if lyapunov:
        definition["lyapunov"] = {"tolerance_revolutions": tolerance_revolutions}
    if balance:  # only then, so that stores of unbalanced sweeps keep their hash
        definition["balance"] = {"revolutions": min(_BALANCE_REVOLUTIONS, revolutions)}
    if spectra:  # only then, so that stores of sweeps without spectra keep their hash
        definition["spectra_samples_per_revolution"] = spectra
    store, writer = _open_store(store, definition, speeds.size, static, chunk_size)
    devices = list(jax.devices() if devices is None else devices)
    label = "/".join(names) if grid else names[0]
    execution = _Execution(chunk_size, store, writer, devices, progress, label)
    if mode == "independent":
        exponents = tolerance_revolutions if lyapunov else None
        arrays = _run_independent(members, speeds, x0s, static, execution, exponents, balance)
        direction = np.zeros(speeds.shape, dtype=np.int32)
    else:
        arrays = _run_follow(members, speeds, x0s, static, execution)
        half = values.size // 2
        direction = np.concatenate([np.ones(half, np.int32), -np.ones(half, np.int32)])
        # Each branch starts from its first member's state: no start, no branch.
        started = np.repeat(started.reshape(2, half)[:, :1], half, axis=1).ravel()
    arrays = _without_start(arrays, started)

    def shaped(a):
        a = np.asarray(a)
        return jnp.asarray(a.reshape(shape + a.shape[1:]))

    return Sweep(
        name=tuple(names) if grid else names[0],
        values=tuple(jnp.asarray(v) for v in values) if grid else jnp.asarray(values),
        params=jax.tree.map(shaped, members),
        speed=shaped(speeds),
        direction=shaped(direction),
        revolutions=revolutions,
        mode=mode,
        solver=repr(settings.solver),
        rtol=settings.rtol,
        atol=settings.atol,
        max_steps=settings.max_steps,
        contact=contact,
        # The orders of `full_spectrum` (ascending from -Nyquist), one set for all members.
        order=jnp.asarray(np.sort(np.fft.fftfreq(keep * spectra, 1.0 / spectra)))
        if spectra
        else None,
        **{k: shaped(v) for k, v in arrays.items()},
    )


def _checked_counts(caller, mode, counts, lyapunov, spectra, samples_per_revolution):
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


def _members(caller, params, controls, mode, choice, x0, contact):
    """The flat members of a sweep: the control values (in follow mode both branches,
    ascending then descending), the result shape, and the members' (params, speeds,
    initial states, whether each has a start)."""
    names, values, grid = controls
    if mode == "follow":
        if x0 is not None and not isinstance(x0, str) and np.ndim(x0) != 1:
            raise ValueError("sweep: in follow mode x0 is one state, shape (4,)")
        values = np.concatenate([np.sort(values), np.sort(values)[::-1]])
    # Flat members: (B, len(names)) columns of control values.
    if grid:
        mesh_values = np.meshgrid(*values, indexing="ij")
        flat = np.stack([v.ravel() for v in mesh_values], axis=-1)
        shape = mesh_values[0].shape
    else:
        flat = values[:, None]
        shape = values.shape
    members = _member_params(params, names, flat)
    speeds = _member_speeds(members, names, flat, *choice)
    x0s, started = _initial_states(
        members, x0.reshape(-1, 4) if _is_state_grid(x0, shape) else x0, contact
    )
    check_initial_state(members, x0s, caller)
    return values, shape, (members, speeds, x0s, started)


def _definition(params, controls, choice, mode, x0, static: Members, chunk_size) -> dict:
    """What a sweep store records of the sweep it holds (a store of another is refused)."""
    names, values, grid = controls
    speed_ratio, speed = choice
    settings = static.settings
    return {
        "control": list(names) if grid else names[0],
        "values": [v.tolist() for v in values] if grid else values.tolist(),
        "params": {f: float(getattr(params, f)) for f in PARAM_FIELDS},
        "speed_ratio": None if speed_ratio is None else float(speed_ratio),
        "speed": None if speed is None else float(speed),
        "revolutions": static.revolutions,
        "keep": static.keep,
        "mode": mode,
        "x0": x0 if x0 is None or isinstance(x0, str) else np.asarray(x0, float).tolist(),
        "contact": _describe(settings.contact),
        "solver": repr(settings.solver),
        "rtol": float(settings.rtol),
        "atol": float(settings.atol),
        "max_steps": settings.max_steps,
        "chunk_size": chunk_size,
        "code": code_fingerprint(),
    }


def _balance(caller, balance, mode, members: int, chunk_size: int) -> bool:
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


def _open_store(store, definition: dict, members: int, static: Members, chunk_size: int):
    """The sweep's store (None: none) and whether this process writes it. Every process
    reads the store, so that all agree on which chunks to compute (each chunk is a
    computation all of them join); process 0 alone writes. `members`: all members (in
    follow mode both branches')."""
    writer = store is not None and jax.process_index() == 0
    if writer:
        per_branch = members // (2 if definition["mode"] == "follow" else 1)
        chunks = -(-per_branch // chunk_size)
        check_writable(store, estimate_bytes(members, static.keep, chunks))
    if store is not None:
        store = SweepStore(store, definition, create=writer)
    return store, writer


# The modules whose code decides a member's numbers: the solve and its step control, the
# solvers, the vector field and contact laws, the parameters and initial states, the
# exponents and spectra, and this batch runner. A store's chunks are only comparable when
# all were computed by the same code: a fix in any of them (a changed step rule, a
# different rounding of the forcing) changes results in the last bits or beyond, while
# the version number may not have moved (an editable install, a development checkout).
_ARITHMETIC = (
    "_settings.py",
    "_integrate.py",
    "_solve.py",
    "_controller.py",
    "_tsit5.py",
    "_vector_field.py",
    "_contact",
    "_params.py",
    "_misc.py",
    "_lyapunov.py",
    "_spectrum.py",
    "_sweep.py",
)


def code_fingerprint() -> dict:
    """What a sweep store records of the code that computed its chunks: the rotorjax
    version, the SHA-256 of the sources of `_ARITHMETIC`, and the versions of JAX, jaxlib,
    diffrax and equinox (whose compiled kernels and solvers round too)."""
    from importlib import metadata

    import rotorjax

    here = Path(__file__).parent
    digest = hashlib.sha256()
    for name in _ARITHMETIC:
        files = sorted((here / name).rglob("*.py")) if (here / name).is_dir() else [here / name]
        for file in files:
            digest.update(file.relative_to(here).as_posix().encode() + b"\0")
            digest.update(file.read_bytes())
    versions = {}
    for package in ("jax", "jaxlib", "diffrax", "equinox"):
        try:
            versions[package] = metadata.version(package)
        except metadata.PackageNotFoundError:
            versions[package] = None
    return {"rotorjax": rotorjax.__version__, "source": digest.hexdigest(), **versions}


def _is_state_grid(x0, shape) -> bool:
    return (
        x0 is not None
        and not isinstance(x0, str)
        and len(shape) > 1
        and np.shape(x0) == tuple(shape) + (4,)
    )


def _controls(caller: str, name, values, mode: str):
    """`(names, values, grid)`: the controls as a tuple, their values (one 1-D array, or a
    tuple of two for a grid) and whether it is a grid; validated."""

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
            check_control(caller, n)
        return names, tuple(axis(n, v) for n, v in name.items()), True
    check_control(caller, name)
    if values is None:
        raise TypeError(f"{caller}: give the control's values")
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError(
            f"sweep: values must be a non-empty 1-D array of finite numbers, got {values}"
        )
    return (name,), values, False


def _chunk_shapes(
    members: int, keep: int, lead=(), exponents: bool = False, spectra: int = 0
) -> dict:
    lead = tuple(lead) + (members,)
    shapes = dict(
        poincare=lead + (keep, 4),
        final_state=lead + (4,),
        success=lead,
        result=lead,
        num_steps=lead,
        num_rejected=lead,
        max_radius=lead,
    )
    if exponents:
        shapes.update({k: lead for k in _EXPONENT_ARRAYS})
    if spectra:
        shapes["spectrum"] = lead + (keep * spectra,)
    return shapes


def _member_arrays(spectra: int) -> tuple[str, ...]:
    return _MEMBER_ARRAYS + (("spectrum",) if spectra else ())


def _read(store, writer, index, shapes):
    return None if store is None else store.read(index, shapes)


def _write(store, index: int, arrays: dict) -> bool:
    """Write chunk `index`; on failure warn (the sweep goes on, unstored) and return False."""
    try:
        store.write(index, arrays)
    except OSError as error:
        warnings.warn(
            f"rotorjax.sweep: writing chunk {index} to the store {store.path} failed ({error}); "
            "the sweep goes on without storing and returns its results; the chunks already "
            "written stay stored, and rerunning the same sweep resumes from them.",
            RuntimeWarning,
            stacklevel=4,
        )
        return False
    return True


@dataclasses.dataclass(frozen=True)
class _Execution:
    """How a sweep's chunks are run: members per chunk, the store (None: none) and
    whether this process writes it, the devices, the progress bar and its label."""

    chunk_size: int
    store: SweepStore | None
    writer: bool
    devices: list
    progress: bool
    label: str


def _run_independent(
    members, speeds, x0s, static: Members, execution: _Execution, exponents=None, balance=False
) -> dict:
    """Chunks of independent members; `exponents`: None (plain solves) or the
    tolerance-check revolutions of members with Lyapunov exponents; `balance`: run the
    members in the order of their cost (`_cost_order`), results returned in theirs."""
    chunk_size, store, writer = execution.chunk_size, execution.store, execution.writer
    devices, keep, spectra = execution.devices, static.keep, static.spectra
    batch = speeds.size
    n_devices = len(devices)
    mesh = Mesh(np.array(devices), ("batch",)) if n_devices > 1 else None
    # Every chunk is padded to the same width, so that one compilation serves the whole
    # sweep, and each device gets a multiple of _LANES members: XLA's vectorised loops
    # then treat every member alike whatever the device count (a remainder loop rounds
    # differently in the last bit, which adaptive stepping would carry on).
    quantum = _LANES * n_devices
    width = -(-min(chunk_size, batch) // quantum) * quantum

    def chunk(lo, hi, run):
        take = np.minimum(np.arange(lo, lo + width), hi - 1)
        inputs = _shard((_tree_take(members, take), speeds[take], x0s[take]), mesh, P("batch"))
        return {k: _to_numpy(v)[: hi - lo] for k, v in run(*inputs).items()}

    order = None
    if balance:
        order = _read(store, writer, "order", {"order": (batch,)})
        order = None if order is None else order["order"]
        if order is None:
            if store is not None and any(store.path.glob("chunk-*.json")):
                raise ValueError(
                    f"rotorjax.sweep: store {store.path} holds chunks but its member order "
                    "(order.npz) is missing or unreadable, so they cannot be placed; use a "
                    "new store folder, or delete this one to start over"
                )
            order = _cost_order(chunk, batch, width, static, mesh)
            writer = writer and _write(store, "order", {"order": order})
        members, speeds, x0s = _tree_take(members, order), speeds[order], x0s[order]

    def run(*inputs):
        if exponents is None:
            return _independent_chunk(*inputs, static, mesh)
        return _lyapunov_chunk(*inputs, static, exponents, mesh)

    chunks = []
    with _progress(batch, execution.progress, execution.label) as bar:
        for index, lo in enumerate(range(0, batch, chunk_size)):
            hi = min(lo + chunk_size, batch)
            shapes = _chunk_shapes(hi - lo, keep, exponents=exponents is not None, spectra=spectra)
            arrays = _read(store, writer, index, shapes)
            if arrays is None:
                arrays = chunk(lo, hi, run)
                writer = writer and _write(store, index, arrays)
            chunks.append(arrays)
            bar.update(hi - lo)
    out = {k: np.concatenate([c[k] for c in chunks]) for k in shapes}
    if order is not None:
        inverse = np.empty_like(order)
        inverse[order] = np.arange(batch)
        out = {k: v[inverse] for k, v in out.items()}
    return out


def _cost_order(chunk, batch: int, width: int, static: Members, mesh) -> np.ndarray:
    """The members ordered by their cost: integrator steps over a short plain solve of
    `_BALANCE_REVOLUTIONS` revolutions from their starts (stable order among equals).

    Why: the members of a chunk are one `vmap`, whose loop steps until its slowest
    member is done; a chunk mixing a member off the stator with a chaotic rub runs the
    first at the second's cost. A member's step count over its first revolutions predicts
    its count over the rest closely (checked on a map of asymmetric set 2 against
    revolutions 500-1000), so chunks of neighbours in this order hold members of similar
    cost; `benchmarks/regime_map.py --balance off` measures what it buys. The short solve is a second compilation and about
    `_BALANCE_REVOLUTIONS / revolutions` of the sweep's work."""
    short = Members(static.settings, min(_BALANCE_REVOLUTIONS, static.revolutions), 1)

    def run(*inputs):
        return _independent_chunk(*inputs, short, mesh)

    steps = np.concatenate(
        [chunk(lo, min(lo + width, batch), run)["num_steps"] for lo in range(0, batch, width)]
    )
    return np.argsort(steps, kind="stable")


def _run_follow(members, speeds, x0s, static: Members, execution: _Execution) -> dict:
    """The two branches of a follow-mode sweep (upward, downward), chunk after chunk, each
    chunk starting from the state the last one handed on."""
    chunk_size, store, writer = execution.chunk_size, execution.store, execution.writer
    devices, keep, spectra = execution.devices, static.keep, static.spectra
    half = speeds.size // 2
    # Branch axis first: (2, half) for upward and downward continuation.
    branch_params = jax.tree.map(lambda a: np.asarray(a).reshape(2, half), members)
    branch_speeds = speeds.reshape(2, half)
    state = x0s.reshape(2, half, 4)[:, 0]
    local = [d for d in devices if d.process_index == jax.process_index()]
    mesh = Mesh(np.array(local[:2]), ("batch",)) if len(local) >= 2 else None
    width = min(chunk_size, half)
    chunks = []
    with _progress(2 * half, execution.progress, execution.label) as bar:
        for index, lo in enumerate(range(0, half, chunk_size)):
            hi = min(lo + chunk_size, half)
            shapes = _chunk_shapes(hi - lo, keep, lead=(2,), spectra=spectra)
            shapes["next_state"] = (2, 4)
            arrays = _read(store, writer, index, shapes)
            if arrays is None:
                take = np.minimum(np.arange(lo, lo + width), hi - 1)
                inputs = _shard(
                    (_tree_take(branch_params, (slice(None), take)), branch_speeds[:, take], state),
                    mesh,
                    P("batch"),
                )
                _, out = _follow_chunk(*inputs, static, mesh)
                arrays = {k: _to_numpy(v)[:, : hi - lo] for k, v in out.items()}
                arrays["next_state"] = _follow_carry(arrays, state)
                writer = writer and _write(store, index, arrays)
            state = arrays["next_state"]
            chunks.append(arrays)
            bar.update(2 * (hi - lo))
    return {
        k: np.concatenate([c[k] for c in chunks], axis=1).reshape(
            (2 * half,) + chunks[0][k].shape[2:]
        )
        for k in _member_arrays(spectra)
    }


def _follow_carry(arrays: dict, start: np.ndarray) -> np.ndarray:
    """The state the member after a chunk starts from (the last successful member's final
    state on each branch, else the chunk's start)."""
    carry = np.array(start)
    for j in range(arrays["success"].shape[1]):
        ok = arrays["success"][:, j]
        carry = np.where(ok[:, None], arrays["final_state"][:, j], carry)
    return carry
