r"""Parameter sweeps and bifurcation data: many solves of Eqs. (12)-(13) at once.

A sweep member is the solve behind `simulate` with its kept leg cut into one solve per
revolution (`rotorjax._integrate._solve.solve_by_revolution`: under `vmap` a long kept leg
would copy its whole sample buffer at every step), so its Poincaré points are step end
points as `simulate`'s are; the members of a chunk are one `jax.vmap` of that solve, and the
chunk is split across devices with `jax.shard_map`. Large sweeps order their members by cost
first (`balance`), so that a chunk does not run its cheap members at the cost of its
dearest.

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
`rotorjax.lyapunov`'s computation (`_lyapunov.estimate_exponents`: the transient, then one
tangent vector carried through `keep` one-revolution solves), vmapped the same way.
"""

import dataclasses
from typing import Literal

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh
from jax.sharding import PartitionSpec as P

from .._analysis._lyapunov import EXPONENT_OUTCOMES, Plan, estimate_exponents
from .._analysis._spectrum import full_amplitude
from .._integrate._settings import Integration, integration
from .._integrate._solve import (
    max_contact_radius,
    member_settings,
    solve_by_revolution,
)
from .._integrate._tsit5 import UnrolledTsit5
from .._model._contact import AbstractContact, HardContact
from .._model._misc import check_int, check_tolerances
from .._model._params import RotorParams
from .._model._rigid import as_model
from .._results import recode
from ._definition import chunk_shapes, member_arrays, sweep_definition
from ._devices import shard, to_numpy
from ._members import (
    BALANCE_REVOLUTIONS,
    Members,
    checked_counts,
    controls,
    follow_carry,
    members_max_steps,
    refuse_traced,
    shared_leaves,
    sweep_members,
    tree_take,
    use_balance,
    without_start,
)
from ._progress import progress_bar
from ._result import Sweep as Sweep
from ._store import SweepStore, open_store, read_chunk, write_chunk

_DEFAULT_CHUNK = 256
_LANES = 8
# Waveform samples of the extra revolution after the end that measures the largest radius.
_RADIUS_SAMPLES = 64


def _max_radius(p, n, x, settings: Integration):
    """The largest radius (m) over one revolution from `x` (at a whole revolution, so the
    forcing's phase is 0), sampled `_RADIUS_SAMPLES` times, at the rub node (the
    stator's), whichever node the model observes; NaN if that solve fails."""
    return max_contact_radius(p, n, x, member_settings(settings), _RADIUS_SAMPLES)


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
        out["spectrum"] = full_amplitude(response)[1]
    return out


def _shard_members(local, mesh):
    """`local(shared, *batched)` over the mesh: `shared` (the leaves every member has
    alike, `shared_leaves`) replicated, the rest split along the members."""
    if mesh is None:
        return local
    # check_vma=False: diffrax's loops mix per-member and replicated values in the
    # branches of a cond, which the varying-axis checker rejects.
    return jax.shard_map(
        local,
        mesh=mesh,
        in_specs=(P(), P("batch"), P("batch"), P("batch")),
        out_specs=P("batch"),
        check_vma=False,
    )


def _vmapped(member):
    """`member(p, n, x)` vmapped over the members' own leaves, speeds and starts, with the
    leaves they share (`shared`, None for none) broadcast: the shared matrices of a model
    stay one matrix, so that its matrix-vector products are one product over the batch."""

    def local(shared, params, speeds, x0s):
        def one(p, n, x):
            return member(p if shared is None else eqx.combine(p, shared), n, x)

        return jax.vmap(one)(params, speeds, x0s)

    return local


@eqx.filter_jit
def _independent_chunk(shared, params, speeds, x0s, members: Members, mesh):
    # `solve_by_revolution` chooses the derivative-free settings a sweep member needs.
    def member(p, n, x):
        response = solve_by_revolution(p, n, x, members.settings, members.window())
        return _member_outputs(response, p, n, members)

    return _shard_members(_vmapped(member), mesh)(shared, params, speeds, x0s)


@eqx.filter_jit
def _lyapunov_chunk(
    shared, params, speeds, x0s, members: Members, tolerance_revolutions: int, mesh
):
    """Members with exponents: `rotorjax.lyapunov`'s computation (`estimate_exponents`, one tangent
    vector), vmapped; its states at the start of every revolution of the window are the
    Poincaré points."""
    settings = dataclasses.replace(members.settings, adjoint=diffrax.ForwardMode())
    transient = members.revolutions - members.keep
    plan = Plan(transient, members.keep, 1, tolerance_revolutions)

    def member(p, n, x):
        out = estimate_exponents(p, n, x, settings, plan)
        code = out["code"]
        success = code == 0
        nan = jnp.asarray(jnp.nan)
        final = jnp.where(success, out["final_state"], nan)
        return dict(
            # The observed node's (u_x, u_x', u_y, u_y') of the whole states (a model's).
            poincare=jnp.where(success, as_model(p).output(out["poincare"]), nan),
            final_state=final,
            success=success,
            result=recode(code, EXPONENT_OUTCOMES, Sweep.outcomes),
            num_steps=jnp.asarray(-1),
            num_rejected=jnp.asarray(-1),
            max_radius=jnp.where(
                success, _max_radius(p, n, out["final_state"], members.settings), nan
            ),
            lyapunov=jnp.where(success, out["exponents"][0], nan),
            lyapunov_stderr=jnp.where(success, out["stderr"], nan),
            lyapunov_tolerance_error=jnp.where(success, out["tolerance_error"], nan),
        )

    return _shard_members(_vmapped(member), mesh)(shared, params, speeds, x0s)


@eqx.filter_jit
def _follow_chunk(shared, params, speeds, starts, members: Members, mesh):
    def local(shared, params, speeds, starts):
        def branch(p, n, start):
            def member(x, pn):
                pm = pn[0] if shared is None else eqx.combine(pn[0], shared)
                response = solve_by_revolution(pm, pn[1], x, members.settings, members.window())
                # A failed member hands on the state it started from, so that the rest of
                # the branch goes on from the last good attractor instead of from NaN.
                x_next = jnp.where(response.success, response.final_state, x)
                return x_next, _member_outputs(response, pm, pn[1], members)

            return jax.lax.scan(member, start, (p, n))

        return jax.vmap(branch)(params, speeds, starts)

    return _shard_members(local, mesh)(shared, params, speeds, starts)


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
    grid of two, keeping the Poincaré points (the data of Figs. 18-22) and, on request,
    each member's largest Lyapunov exponent and full spectrum.

    **Arguments:**

    - `params`: the base `RotorParams` or model (an `FERotor`; `FERotor.observed_at(node)`
      sweeps a bearing probe): every member equals it but for the control. Or a stack of
      models, one per member (`FERotor.stack`), swept over `"speed"`.
    - `name`: the control: `"speed_ratio"` ($n/\bar\omega_n$), `"speed"` ($n$, rad/s), a
      scalar parameter (`"kxy"`, `"c"`, `"mu"`, `"kc"`; an `FERotor`'s `"delta"`, `"g"`,
      `"stator_mass"`, ...), or a ratio: `"kxx/kyy"` ($k_{xx}$ = value $\cdot k_{yy}$,
      Figs. 19-20) or `"kxy/kyy"` (Fig. 18). Or a dict of two controls and their 1-D
      values (no `values`): the grid, member `[i, j]` at `v1[i]`, `v2[j]`; at most one of
      them the speed; independent mode only.
    - `values`: the control values, a 1-D array.
    - `speed_ratio` or `speed`: exactly one when the control is not the speed:
      `speed_ratio` is each member's $n/\bar\omega_n$ (its $n$ follows a varied stiffness),
      `speed` one $n$ (rad/s) for every member.
    - `revolutions`, `keep`, `contact`, `rtol`, `atol`: as in `simulate`; `max_steps`: the
      step budget per revolution of each member (None: the largest member default).
    - `mode`: `"independent"` (each member from `x0`) or `"follow"` (each member from the
      previous one's final state, run upward and downward through the values).
    - `x0`: None (the static deflection), `"equilibrium"` (a `RotorParams`), a state, or
      (independent mode) one state per member, shape `(B, state_size)`.
    - `solver`: default `UnrolledTsit5()`.
    - `chunk_size`: members per chunk (default 256; memory O(`chunk_size` x `keep`)); in
      follow mode, continuation steps per chunk (default 16).
    - `store`: a folder keeping each finished chunk; the same call again resumes there.
    - `devices`: the devices to spread members over (default `jax.devices()`; follow mode
      uses at most two); `progress`: show a progress bar.
    - `lyapunov`: also each member's largest Lyapunov exponent over the kept revolutions
      (`rotorjax.lyapunov`'s method; independent mode only); `tolerance_revolutions`: the
      revolutions of its tolerance check per member (0: none).
    - `spectra`: also each member's full spectrum of its kept revolutions (`Sweep.spectrum`,
      `Sweep.order`), from `samples_per_revolution` samples a revolution (default 32).
    - `balance`: run the members in the order of their cost (None: on for an independent
      sweep of at least 1024 members and 4 chunks).

    **Returns:** a `Sweep`. A failed member has `success=False` and NaN Poincaré points;
    the others are unaffected.

    **Raises:** `ValueError` for an argument outside its range (named) and for a `store`
    of a different sweep; `TypeError` for traced `params` or values (a sweep is not
    differentiable: differentiate `simulate`, or `jax.vmap` of it).

    How a member is solved, what balancing does, and the costs: docs/sweeps.md.
    """
    caller = "sweep"
    grid_values = name if isinstance(name, dict) else None
    refuse_traced(caller, params, (values, grid_values, speed_ratio, speed, x0))
    model = as_model(params, caller)
    names, values, grid = controls(caller, name, values, mode, model)
    counts = (revolutions, keep, tolerance_revolutions)
    revolutions, keep, tolerance_revolutions, spectra = checked_counts(
        caller, mode, counts, lyapunov, spectra, samples_per_revolution
    )
    check_tolerances(caller, rtol, atol)
    if max_steps is not None:
        check_int(caller, "max_steps", max_steps)
    default_chunk = _DEFAULT_CHUNK if mode == "independent" else 16
    chunk_size = check_int(
        caller, "chunk_size", default_chunk if chunk_size is None else chunk_size
    )
    if model.member_count is None and jnp.ndim(model.clearance) != 0:
        raise ValueError("sweep: params must be one parameter set (scalar fields), not a batch")
    values, shape, (members, speeds, x0s, started) = sweep_members(
        caller, model, (names, values, grid), mode, (speed_ratio, speed), x0, contact
    )
    settings = integration(
        caller,
        contact=contact,
        solver=UnrolledTsit5() if solver is None else solver,
        rtol=rtol,
        atol=atol,
        max_steps=members_max_steps(members, speeds) if max_steps is None else max_steps,
        traced=False,
    )
    static = Members(settings, revolutions, keep, spectra)
    balance = use_balance(caller, balance, mode, speeds.size, chunk_size)
    definition = None
    if store is not None:  # what a store records; without one, not worth its cost
        definition = sweep_definition(
            model, (names, values, grid), (speed_ratio, speed), mode, x0, static, chunk_size
        )
        if lyapunov:
            definition["lyapunov"] = {"tolerance_revolutions": tolerance_revolutions}
        if balance:  # only then, so that stores of unbalanced sweeps keep their hash
            definition["balance"] = {"revolutions": min(BALANCE_REVOLUTIONS, revolutions)}
        if spectra:  # only then, so that stores of sweeps without spectra keep their hash
            definition["spectra_samples_per_revolution"] = spectra
    store, writer = open_store(store, definition, speeds.size, static, chunk_size)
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
    arrays = without_start(arrays, started)

    def shaped(a):
        a = np.asarray(a)
        if a.ndim and a.shape[0] > 1 and a.strides[0] == 0:
            # A leaf every member has alike (a broadcast view, `member_models`): broadcast
            # on the device rather than copied member by member to it.
            return jnp.broadcast_to(jnp.asarray(a[0]), shape + a.shape[1:])
        return jnp.asarray(a.reshape(shape + a.shape[1:]))

    return Sweep(
        name=tuple(names) if grid else names[0],
        values=tuple(jnp.asarray(v) for v in values) if grid else jnp.asarray(values),
        params=jax.tree.map(shaped, members.public),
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
    members, shared = shared_leaves(members)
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
        inputs = shard((tree_take(members, take), speeds[take], x0s[take]), mesh, P("batch"))
        return {
            k: to_numpy(v)[: hi - lo] for k, v in run(shard(shared, mesh, P()), *inputs).items()
        }

    order = None
    if balance:
        order = read_chunk(store, writer, "order", {"order": (batch,)})
        order = None if order is None else order["order"]
        if order is None:
            if store is not None and any(store.path.glob("chunk-*.json")):
                raise ValueError(
                    f"rotorjax.sweep: store {store.path} holds chunks but its member order "
                    "(order.npz) is missing or unreadable, so they cannot be placed; use a "
                    "new store folder, or delete this one to start over"
                )
            order = _cost_order(chunk, batch, width, static, mesh)
            writer = writer and write_chunk(store, "order", {"order": order})
        members, speeds, x0s = tree_take(members, order), speeds[order], x0s[order]

    def run(*inputs):
        if exponents is None:
            return _independent_chunk(*inputs, static, mesh)
        return _lyapunov_chunk(*inputs, static, exponents, mesh)

    chunks = []
    with progress_bar(batch, execution.progress, execution.label) as bar:
        for index, lo in enumerate(range(0, batch, chunk_size)):
            hi = min(lo + chunk_size, batch)
            shapes = chunk_shapes(
                hi - lo, keep, exponents=exponents is not None, spectra=spectra, size=x0s.shape[-1]
            )
            arrays = read_chunk(store, writer, index, shapes)
            if arrays is None:
                arrays = chunk(lo, hi, run)
                writer = writer and write_chunk(store, index, arrays)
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
    `BALANCE_REVOLUTIONS` revolutions from their starts (stable order among equals).

    Why: the members of a chunk are one `vmap`, whose loop steps until its slowest
    member is done; a chunk mixing a member off the stator with a chaotic rub runs the
    first at the second's cost. A member's step count over its first revolutions predicts
    its count over the rest closely (checked on a map of asymmetric set 2 against
    revolutions 500-1000), so chunks of neighbours in this order hold members of similar
    cost; `benchmarks/regime_map.py --balance off` measures what it buys. The short solve is a second compilation and about
    `BALANCE_REVOLUTIONS / revolutions` of the sweep's work."""
    short = Members(static.settings, min(BALANCE_REVOLUTIONS, static.revolutions), 1)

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
    members, shared = shared_leaves(members)
    # Branch axis first: (2, half) for upward and downward continuation.
    branch_params = jax.tree.map(
        lambda a: np.asarray(a).reshape((2, half) + np.shape(a)[1:]), members
    )
    branch_speeds = speeds.reshape(2, half)
    state = x0s.reshape(2, half, -1)[:, 0]
    local = [d for d in devices if d.process_index == jax.process_index()]
    mesh = Mesh(np.array(local[:2]), ("batch",)) if len(local) >= 2 else None
    width = min(chunk_size, half)
    chunks = []
    with progress_bar(2 * half, execution.progress, execution.label) as bar:
        for index, lo in enumerate(range(0, half, chunk_size)):
            hi = min(lo + chunk_size, half)
            shapes = chunk_shapes(hi - lo, keep, lead=(2,), spectra=spectra, size=state.shape[-1])
            shapes["next_state"] = (2, state.shape[-1])
            arrays = read_chunk(store, writer, index, shapes)
            if arrays is None:
                take = np.minimum(np.arange(lo, lo + width), hi - 1)
                inputs = shard(
                    (tree_take(branch_params, (slice(None), take)), branch_speeds[:, take], state),
                    mesh,
                    P("batch"),
                )
                _, out = _follow_chunk(shard(shared, mesh, P()), *inputs, static, mesh)
                arrays = {k: to_numpy(v)[:, : hi - lo] for k, v in out.items()}
                arrays["next_state"] = follow_carry(arrays, state)
                writer = writer and write_chunk(store, index, arrays)
            state = arrays["next_state"]
            chunks.append(arrays)
            bar.update(2 * (hi - lo))
    return {
        k: np.concatenate([c[k] for c in chunks], axis=1).reshape(
            (2 * half,) + chunks[0][k].shape[2:]
        )
        for k in member_arrays(spectra)
    }
