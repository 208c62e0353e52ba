r"""Parameter sweeps and bifurcation data: many solves of Eqs. (12)-(13) at once.

A sweep member is the solve behind `simulate` (`rotorjax._solve._solve`) with one
waveform sample per revolution, so its Poincaré points are the same step end points that
`simulate` returns; the members of a chunk are one `jax.vmap` of that solve, and the chunk
is split across devices with `jax.shard_map`.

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
all hosts see, so that a resumed run on any host finds it).
"""

import dataclasses
import os
import re
from typing import Literal

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding
from jax.sharding import PartitionSpec as P

from ._contact import AbstractContact, HardContact
from ._custom_types import Array, Bool, Float, Int
from ._misc import (
    PARAM_FIELDS,
    apply_control,
    check_control,
    check_int,
    check_speed_choice,
    check_tolerances,
    equilibrium_solve,
    resolve_max_steps,
    static_state,
)
from ._params import RotorParams
from ._solve import _REASONS, _solve
from ._spectrum import _full_amplitude
from ._store import SweepStore
from ._tsit5 import UnrolledTsit5

_DEFAULT_CHUNK = 256
_LANES = 8
# Stored per member; `poincare` and `final_state` also carry the keep and state axes.
_MEMBER_ARRAYS = ("poincare", "final_state", "success", "result", "num_steps", "num_rejected")


class Sweep(eqx.Module):
    r"""The Poincaré return points of every member of a sweep.

    Members are indexed by the leading axis `batch`. In `mode="independent"` member `i` is
    `values[i]`; in `mode="follow"` the first half of the members is the upward
    continuation (values ascending) and the second half the downward one (descending),
    told apart by `direction`.

    **Fields:**

    - `name`: the control parameter; `values`: its value for each member, shape `(B,)`.
    - `params`: the `RotorParams` of each member (every field of shape `(B,)`).
    - `speed`: shaft speed $n$ of each member (rad/s), shape `(B,)`.
    - `direction`: `0` for independent members, `+1` upward, `-1` downward continuation.
    - `poincare`: states at $\tau = 2\pi k$, $k = $ `revolutions - keep, ..., revolutions - 1`,
      shape `(B, keep, 4)`; NaN for failed members.
    - `final_state`: each member's state at $\tau = 2\pi\,$`revolutions`, shape `(B, 4)`.
    - `success`, `result`: per member, whether its solve succeeded and the failure code
      (`reason` gives words).
    - `num_steps`, `num_rejected`: integrator steps (accepted and rejected) and rejected
      steps of each member.
    - `revolutions`, `mode`: as passed to `sweep`.
    - `order`, `spectrum`: with `sweep(..., spectra=True)`, the full-spectrum orders
      (ascending, < 0 backward whirl), shape `(bins,)`, and each member's whirl amplitude
      (m) at them over its kept revolutions, shape `(B, bins)` (NaN for failed members);
      otherwise None.
    - `solver`, `rtol`, `atol`, `max_steps`: the integrator settings of every member (the
      solver's repr, tolerances, step budget per revolution).
    """

    name: str = eqx.field(static=True)
    values: Float[Array, " batch"]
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
    order: Float[Array, " bins"] | None = None
    spectrum: Float[Array, "batch bins"] | None = None
    solver: str | None = eqx.field(static=True, default=None)
    rtol: float | None = eqx.field(static=True, default=None)
    atol: float | None = eqx.field(static=True, default=None)
    max_steps: int | None = eqx.field(static=True, default=None)

    @property
    def speed_ratio(self) -> Float[Array, " batch"]:
        r"""$n / \bar\omega_n$ of each member."""
        return self.speed / self.params.omega_bar

    @property
    def reason(self) -> list[str]:
        """Why each member failed, in words ("success" for those that did not)."""
        return [_REASONS[int(c)] for c in np.asarray(self.result)]

    def check(self) -> "Sweep":
        """Raise `RuntimeError` naming the failed members and the first reason if any
        member failed; else return self."""
        ok = np.asarray(self.success)
        if not np.all(ok):
            bad = np.flatnonzero(~ok)
            first = int(bad[0])
            raise RuntimeError(
                f"rotorjax: {bad.size} of {ok.size} sweep members failed, first #{first} "
                f"({self.name} = {float(self.values[first]):g}): {self.reason[first]}"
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


def _member_params(params: RotorParams, name: str, values: np.ndarray) -> RotorParams:
    batched = RotorParams(
        **{f: np.full(values.shape, float(getattr(params, f))) for f in PARAM_FIELDS}
    )
    if name in ("speed_ratio", "speed"):
        return batched
    # RotorParams validates every member, naming the parameter.
    members, _ = apply_control(batched, None, name, values)
    return members


def _member_speeds(members: RotorParams, name: str, values, speed_ratio, speed) -> np.ndarray:
    omega_bar = np.asarray(members.omega_bar)
    if name in ("speed_ratio", "speed"):
        if speed_ratio is not None or speed is not None:
            raise TypeError(f"sweep: the control is {name!r}; do not pass speed_ratio or speed")
        speeds = values * omega_bar if name == "speed_ratio" else values.copy()
    else:
        check_speed_choice("sweep", speed_ratio, speed)
        if speed is None:
            speeds = float(speed_ratio) * omega_bar
        else:
            speeds = np.full(values.shape, float(speed))
    if not np.all(np.isfinite(speeds) & (speeds > 0)):
        raise ValueError(f"sweep: shaft speeds must be finite and > 0, got {speeds}")
    return speeds


def _initial_states(members: RotorParams, x0, contact: AbstractContact) -> np.ndarray:
    """Initial state of each member, shape (B, 4)."""
    batch = np.shape(members.m)[0]
    if x0 is None:
        return np.asarray(jax.vmap(static_state)(members))
    if isinstance(x0, str):
        if x0 != "equilibrium":
            raise ValueError(
                f"sweep: x0 must be None, 'equilibrium' or states [ux, ux', uy, uy'], got {x0!r}"
            )
        u, ok, _ = jax.vmap(equilibrium_solve, in_axes=(0, None))(members, contact)
        ok = np.asarray(ok)
        if not np.all(ok):
            raise RuntimeError(
                f"rotorjax.sweep: no static equilibrium found for {int((~ok).sum())} members "
                f"(first #{int(np.argmin(ok))}); pass x0 explicitly"
            )
        u = np.asarray(u)
        zero = np.zeros(batch)
        return np.stack([u[:, 0], zero, u[:, 1], zero], axis=-1)
    x0 = np.asarray(x0, dtype=np.float64)
    if x0.shape not in ((4,), (batch, 4)):
        raise ValueError(
            f"sweep: x0 must be a state of shape (4,) or one per value, shape ({batch}, 4); "
            f"got shape {x0.shape}"
        )
    if not np.all(np.isfinite(x0)):
        raise ValueError("sweep: x0 must be finite")
    return np.array(np.broadcast_to(x0, (batch, 4)))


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


def _member_outputs(response, spectra: int) -> dict:
    out = dict(
        poincare=response.poincare,
        final_state=response.final_state,
        success=response.success,
        result=response.result,
        num_steps=response.num_steps,
        num_rejected=response.num_rejected,
    )
    if spectra:
        # The full spectrum, not the waveform, is kept: O(members x frequencies) memory.
        out["spectrum"] = _full_amplitude(response)[1]
    return out


@eqx.filter_jit
def _independent_chunk(params, speeds, x0s, contact, solver, rtol, atol, revolutions, keep,
                       max_steps, mesh, spectra=0):  # fmt: skip
    # ForwardMode runs diffrax's plain while loops: a sweep is never reverse-differentiated,
    # so the checkpointing of RecursiveCheckpointAdjoint's loop would be pure overhead.
    # switching=False: the control that keeps steps off the hard law's kink is for
    # derivatives; in a vmapped member it costs more time per step than the steps it saves.
    def member(p, n, x):
        response = _solve(p, n, x, contact, solver, rtol, atol, revolutions, keep,
                          max(spectra, 1), max_steps, diffrax.ForwardMode(),
                          fast_forcing=True, switching=False)  # fmt: skip
        return _member_outputs(response, spectra)

    local = jax.vmap(member)
    if mesh is not None:
        # check_vma=False: diffrax's loops mix per-member and replicated values in the
        # branches of a cond, which the varying-axis checker rejects.
        local = jax.shard_map(local, mesh=mesh, in_specs=P("batch"), out_specs=P("batch"),
                              check_vma=False)
    return local(params, speeds, x0s)


@eqx.filter_jit
def _follow_chunk(params, speeds, starts, contact, solver, rtol, atol, revolutions, keep,
                  max_steps, mesh, spectra=0):  # fmt: skip
    def branch(p, n, start):
        def member(x, pn):
            response = _solve(pn[0], pn[1], x, contact, solver, rtol, atol, revolutions, keep,
                              max(spectra, 1), max_steps, diffrax.ForwardMode(),
                              fast_forcing=True, switching=False)  # fmt: skip
            # A failed member hands on the state it started from, so that the rest of the
            # branch goes on from the last good attractor instead of from NaN.
            x_next = jnp.where(response.success, response.final_state, x)
            return x_next, _member_outputs(response, spectra)

        return jax.lax.scan(member, start, (p, n))

    local = jax.vmap(branch)
    if mesh is not None:
        local = jax.shard_map(local, mesh=mesh, in_specs=P("batch"), out_specs=P("batch"),
                              check_vma=False)
    return local(params, speeds, starts)


def _progress(total: int, enabled: bool, name: str):
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="member", desc=f"sweep {name}", disable=not enabled,
                smoothing=0.1)  # fmt: skip


def sweep(
    params: RotorParams,
    name: str,
    values,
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
    spectra: bool = False,
    samples_per_revolution: int | None = None,
) -> Sweep:
    r"""Solve Eqs. (12)-(13) for every value of one control parameter; keep the Poincaré
    return points (the data of a bifurcation diagram, Figs. 18-22).

    **Arguments:**

    - `params`: the base `RotorParams`; every member equals it but for the control.
    - `name`: the control: `"speed_ratio"` ($n/\bar\omega_n$), `"speed"` ($n$, rad/s), any
      `RotorParams` field (`"kxy"`, `"c"`, `"mu"`, `"kc"`, ...), or one of the paper's
      ratios `"kxx/kyy"` ($k_{xx}$ = value $\cdot k_{yy}$, $k_{yy}$ fixed; Figs. 19-20) and
      `"kxy/kyy"` ($k_{xy}$ = value $\cdot k_{yy}$; Fig. 18).
    - `values`: the control values, a 1-D array.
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
    - `spectra`: also keep each member's full spectrum of its kept revolutions
      (`rotorjax.full_spectrum`, Hann window) in `Sweep.spectrum`, with the orders in
      `Sweep.order`: the data of a cascade plot (`rotorjax.plot.cascade_figure`). Memory
      O(members x `keep` x `samples_per_revolution`) floats; the waveforms are not kept.
    - `samples_per_revolution`: waveform samples per kept revolution behind the spectra
      (default 32: orders up to 16), only with `spectra=True`. The Poincaré points are
      the same step end points either way.

    **Returns:** a `Sweep`. Failed members (step budget exhausted, divergence) have
    `success=False` and NaN Poincaré points; the other members are unaffected.

    A member is the solve of `simulate(member_params, speed=member_speed, x0=...,
    revolutions=..., keep=..., solver=UnrolledTsit5())` (`rotorjax._solve._solve`), with the
    forcing's sin/cos from `VectorField(fast_forcing=True)`. Batched and scalar XLA kernels round
    differently now and then in the last bit; adaptive step-size decisions carry such a
    bit on, so results agree to the integration error (1e-7 to 2e-6 of the clearance on the
    Fig. 4 case at rtol 1e-9, as the README states), not bit for bit; the same holds between
    runs on different numbers of devices. With `solver=diffrax.Tsit5(scan_kind="bounded")`
    the device count changes no bit (at a higher cost per step).
    """
    caller = "sweep"
    check_control(caller, name)
    if not isinstance(spectra, bool):
        raise TypeError(f"{caller}: spectra must be True or False, got {spectra!r}")
    if samples_per_revolution is not None and not spectra:
        raise ValueError(f"{caller}: samples_per_revolution is used only with spectra=True")
    spectra = check_int(caller, "samples_per_revolution", 32 if samples_per_revolution is None
                        else samples_per_revolution, 2) if spectra else 0  # fmt: skip
    if mode not in ("independent", "follow"):
        raise ValueError(f"{caller}: mode must be 'independent' or 'follow', got {mode!r}")
    # The forcing's fast sin/cos are accurate for |tau| < 1.6e6.
    revolutions = check_int(caller, "revolutions", revolutions, 1, 250_000)
    keep = check_int(caller, "keep", keep, 1, revolutions)
    max_steps = resolve_max_steps(caller, max_steps)
    check_tolerances(caller, rtol, atol)
    rtol, atol = float(rtol), float(atol)
    default_chunk = _DEFAULT_CHUNK if mode == "independent" else 16
    chunk_size = check_int(
        caller, "chunk_size", default_chunk if chunk_size is None else chunk_size
    )
    if jnp.ndim(params.m) != 0:
        raise ValueError("sweep: params must be one parameter set (scalar fields), not a batch")
    values = np.asarray(values, dtype=np.float64)
    if values.ndim != 1 or values.size == 0 or not np.all(np.isfinite(values)):
        raise ValueError(
            f"sweep: values must be a non-empty 1-D array of finite numbers, got {values}"
        )
    if mode == "follow":
        if x0 is not None and not isinstance(x0, str) and np.ndim(x0) != 1:
            raise ValueError("sweep: in follow mode x0 is one state, shape (4,)")
        values = np.concatenate([np.sort(values), np.sort(values)[::-1]])
    solver = UnrolledTsit5() if solver is None else solver
    members = _member_params(params, name, values)
    speeds = _member_speeds(members, name, values, speed_ratio, speed)
    x0s = _initial_states(members, x0, contact)

    definition = {
        "control": name,
        "values": values.tolist(),
        "params": {f: float(getattr(params, f)) for f in PARAM_FIELDS},
        "speed_ratio": None if speed_ratio is None else float(speed_ratio),
        "speed": None if speed is None else float(speed),
        "revolutions": revolutions,
        "keep": keep,
        "mode": mode,
        "x0": x0 if x0 is None or isinstance(x0, str) else np.asarray(x0, float).tolist(),
        "contact": _describe(contact),
        "solver": repr(solver),
        "rtol": float(rtol),
        "atol": float(atol),
        "max_steps": max_steps,
        "chunk_size": chunk_size,
    }
    if spectra:  # only then, so that stores of sweeps without spectra keep their hash
        definition["spectra_samples_per_revolution"] = spectra
    # Every process reads the store, so that all agree on which chunks to compute (each
    # chunk is a computation all of them join); process 0 alone writes.
    writer = store is not None and jax.process_index() == 0
    if store is not None:
        store = SweepStore(store, definition, create=writer)
    devices = list(jax.devices() if devices is None else devices)
    static = (contact, solver, float(rtol), float(atol), revolutions, keep, max_steps, spectra)

    if mode == "independent":
        arrays = _run_independent(members, speeds, x0s, static, chunk_size, store, writer,
                                  devices, progress, name)  # fmt: skip
        direction = np.zeros(values.shape, dtype=np.int32)
    else:
        arrays = _run_follow(members, speeds, x0s, static, chunk_size, store, writer,
                             devices, progress, name)  # fmt: skip
        half = values.size // 2
        direction = np.concatenate([np.ones(half, np.int32), -np.ones(half, np.int32)])

    return Sweep(
        name=name,
        values=jnp.asarray(values),
        params=members,
        speed=jnp.asarray(speeds),
        direction=jnp.asarray(direction),
        revolutions=revolutions,
        mode=mode,
        solver=repr(solver), rtol=rtol, atol=atol, max_steps=max_steps,
        # The orders of `full_spectrum` (ascending from -Nyquist), one set for all members.
        order=jnp.asarray(np.sort(np.fft.fftfreq(keep * spectra, 1.0 / spectra)))
        if spectra else None,
        **{k: jnp.asarray(v) for k, v in arrays.items()},
    )  # fmt: skip


def _chunk_shapes(members: int, keep: int, lead=(), spectra: int = 0) -> dict:
    lead = tuple(lead) + (members,)
    shapes = dict(poincare=lead + (keep, 4), final_state=lead + (4,), success=lead,
                  result=lead, num_steps=lead, num_rejected=lead)  # fmt: skip
    if spectra:
        shapes["spectrum"] = lead + (keep * spectra,)
    return shapes


def _member_arrays(spectra: int) -> tuple[str, ...]:
    return _MEMBER_ARRAYS + (("spectrum",) if spectra else ())


def _read(store, writer, index, shapes):
    return None if store is None else store.read(index, shapes)


def _run_independent(members, speeds, x0s, static, chunk_size, store, writer, devices,
                     progress, name) -> dict:  # fmt: skip
    contact, solver, rtol, atol, revolutions, keep, max_steps, spectra = static
    batch = speeds.size
    n_devices = len(devices)
    mesh = Mesh(np.array(devices), ("batch",)) if n_devices > 1 else None
    # Every chunk is padded to the same width, so that one compilation serves the whole
    # sweep, and each device gets a multiple of _LANES members: XLA's vectorised loops
    # then treat every member alike whatever the device count (a remainder loop rounds
    # differently in the last bit, which adaptive stepping would carry on).
    quantum = _LANES * n_devices
    width = -(-min(chunk_size, batch) // quantum) * quantum
    chunks = []
    with _progress(batch, progress, name) as bar:
        for index, lo in enumerate(range(0, batch, chunk_size)):
            hi = min(lo + chunk_size, batch)
            arrays = _read(store, writer, index, _chunk_shapes(hi - lo, keep, spectra=spectra))
            if arrays is None:
                take = np.minimum(np.arange(lo, lo + width), hi - 1)
                inputs = _shard((_tree_take(members, take), speeds[take], x0s[take]), mesh,
                                P("batch"))  # fmt: skip
                out = _independent_chunk(*inputs, contact, solver, rtol, atol, revolutions, keep,
                                         max_steps, mesh, spectra)  # fmt: skip
                arrays = {k: _to_numpy(v)[: hi - lo] for k, v in out.items()}
                if writer:
                    store.write(index, arrays)
            chunks.append(arrays)
            bar.update(hi - lo)
    return {k: np.concatenate([c[k] for c in chunks]) for k in _member_arrays(spectra)}


def _run_follow(members, speeds, x0s, static, chunk_size, store, writer, devices, progress,
                name) -> dict:  # fmt: skip
    contact, solver, rtol, atol, revolutions, keep, max_steps, spectra = static
    half = speeds.size // 2
    # Branch axis first: (2, half) for upward and downward continuation.
    branch_params = jax.tree.map(lambda a: np.asarray(a).reshape(2, half), members)
    branch_speeds = speeds.reshape(2, half)
    state = x0s.reshape(2, half, 4)[:, 0]
    local = [d for d in devices if d.process_index == jax.process_index()]
    mesh = Mesh(np.array(local[:2]), ("batch",)) if len(local) >= 2 else None
    width = min(chunk_size, half)
    chunks = []
    with _progress(2 * half, progress, name) as bar:
        for index, lo in enumerate(range(0, half, chunk_size)):
            hi = min(lo + chunk_size, half)
            shapes = _chunk_shapes(hi - lo, keep, lead=(2,), spectra=spectra)
            shapes["next_state"] = (2, 4)
            arrays = _read(store, writer, index, shapes)
            if arrays is None:
                take = np.minimum(np.arange(lo, lo + width), hi - 1)
                inputs = _shard((_tree_take(branch_params, (slice(None), take)),
                                 branch_speeds[:, take], state), mesh, P("batch"))  # fmt: skip
                _, out = _follow_chunk(*inputs, contact, solver, rtol, atol, revolutions, keep,
                                       max_steps, mesh, spectra)  # fmt: skip
                arrays = {k: _to_numpy(v)[:, : hi - lo] for k, v in out.items()}
                arrays["next_state"] = _follow_carry(arrays, state)
                if writer:
                    store.write(index, arrays)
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
