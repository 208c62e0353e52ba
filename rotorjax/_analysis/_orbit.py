r"""Measured orbits: proximity-probe records of the rotor, and synthetic ones for testing.

An orbit is two orthogonal displacement signals $x(t), y(t)$ (m) sampled at times $t$ (s)
at a constant shaft speed $n$ (rad/s). Time is keyphasor-aligned: $t = 0$ is a keyphasor
pulse, so that the imbalance force is $m e n^2(\cos nt, \sin nt)$ as in Eqs. (10)-(11) and
$\tau = n t$ is the imbalance phase of the scaled equations (12)-(13).
"""

import math
import warnings
from pathlib import Path

import diffrax
import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._custom_types import Array, Float, Scalar, Taus
from .._integrate._diffeqsolve import Span, integrate
from .._integrate._settings import Integration, default_solver
from .._integrate._solve import TWO_PI, simulate
from .._layout import Layout, register
from .._model._contact import AbstractHardLaw, HardContact
from .._model._dataset import AbstractSavable
from .._model._misc import check_int, check_real, resolve_speed
from .._model._params import RotorParams
from .._model._rigid import as_model
from ._probes import (
    SPEED_TOLERANCE,
    check_probes,
    keyphasor_reference,
    node_probes,
    probes_to_xy,
    resample_uniform,
    unit_scale,
    xy_to_probes,
)

# The adjoint of the probe record's solve (never differentiated; diffrax's default).
_RECORD_ADJOINT = diffrax.RecursiveCheckpointAdjoint()

# A record shorter than this many revolutions holds too little of the orbit to fit to.
MIN_REVOLUTIONS = 2.0
# Sampling intervals may differ from their median by this fraction (probe-clock jitter).
SAMPLING_TOLERANCE = 1e-3


def _as_float(x):
    return jnp.asarray(x, dtype=jnp.float64)


class Orbit(AbstractSavable):
    """A measured orbit: two orthogonal proximity probes at a constant shaft speed.

    **Fields:**

    - `t`: sample times (s), strictly increasing, uniformly sampled (to
      `SAMPLING_TOLERANCE` relative), keyphasor-aligned (the imbalance phase is
      `speed * t`).
    - `x`, `y`: rotor displacements (m) along the support's x and y axes (y up, gravity in
      -y), the probes' DC gap removed so that 0 is the stator centre.
    - `speed`: shaft speed $n$ (rad/s), > 0.
    - `node`: the node of the rotor the probe pair reads, an integer >= 0 (an `FERotor`'s
      bearing, say), or None (default): the model's observed node (`identify(node=)`).
      A record of several probe pairs is a sequence of orbits, one a node, on one clock.

    Validated on construction: finite values, matching shapes, strictly increasing and
    uniform sampling, at least `MIN_REVOLUTIONS` revolutions. Bad data raise `ValueError`.
    """

    t: Taus = eqx.field(converter=_as_float)
    x: Taus = eqx.field(converter=_as_float)
    y: Taus = eqx.field(converter=_as_float)
    speed: Scalar = eqx.field(converter=_as_float)
    node: int | None = eqx.field(static=True, default=None)

    def __check_init__(self):
        node = self.node
        if node is not None and (
            isinstance(node, bool) or not isinstance(node, (int, np.integer)) or node < 0
        ):
            raise ValueError(f"Orbit: node must be None or an integer >= 0, got {node!r}")
        t, x, y = (np.asarray(a) for a in (self.t, self.x, self.y))
        speed = np.asarray(self.speed)
        if speed.shape != () or not np.isfinite(speed) or speed <= 0:
            raise ValueError(f"Orbit: speed must be a finite scalar > 0 rad/s, got {speed}")
        for name, a in (("t", t), ("x", x), ("y", y)):
            if a.ndim != 1:
                raise ValueError(f"Orbit: {name} must be one-dimensional, got shape {a.shape}")
            if not np.all(np.isfinite(a)):
                bad = int(np.flatnonzero(~np.isfinite(a))[0])
                raise ValueError(f"Orbit: {name} must be finite; sample {bad} is {a[bad]}")
        if not (t.shape == x.shape == y.shape):
            raise ValueError(
                f"Orbit: t, x, y must have the same length, got {t.size}, {x.size}, {y.size}"
            )
        if t.size < 8:
            raise ValueError(f"Orbit: need at least 8 samples, got {t.size}")
        dt = np.diff(t)
        if not np.all(dt > 0):
            bad = int(np.flatnonzero(dt <= 0)[0])
            raise ValueError(
                f"Orbit: t must be strictly increasing; t[{bad + 1}] = {t[bad + 1]} <= "
                f"t[{bad}] = {t[bad]}"
            )
        step = np.median(dt)
        jitter = float(np.max(np.abs(dt - step)) / step)
        if jitter > SAMPLING_TOLERANCE:
            raise ValueError(
                f"Orbit: sampling must be uniform (intervals within {SAMPLING_TOLERANCE:g} of "
                f"their median {step:.6g} s), got a relative deviation of {jitter:.3g}; "
                "resample it (from_csv/from_arrays(..., resample=True))"
            )
        revolutions = float(speed) * (t[-1] - t[0]) / TWO_PI
        if revolutions < MIN_REVOLUTIONS:
            raise ValueError(
                f"Orbit: the record must span at least {MIN_REVOLUTIONS:g} shaft revolutions, "
                f"got {revolutions:.3g} (duration {t[-1] - t[0]:.4g} s at speed "
                f"{float(speed):.6g} rad/s)"
            )

    @property
    def tau(self) -> Taus:
        r"""Sample times as imbalance phase $\tau = n t$ (rad)."""
        return self.speed * self.t

    @property
    def revolutions(self) -> float:
        """Number of shaft revolutions the record spans."""
        return float(self.speed * (self.t[-1] - self.t[0]) / TWO_PI)

    @property
    def poincare(self) -> Float[Array, "k 2"]:
        """The Poincaré section at the keyphasor times: $(x, y)$ (m) at $t = 2\\pi k/n$
        (the pulses, t = 0 being one) inside the record, interpolated (cubic, four
        neighbouring samples), shape `(pulses, 2)`."""
        t = np.asarray(self.t)
        n = float(self.speed)
        k = np.arange(math.ceil(n * t[0] / TWO_PI - 1e-12), math.floor(n * t[-1] / TWO_PI) + 1)
        times = TWO_PI * k / n
        step = t[1] - t[0]
        i = np.clip(np.floor((times - t[0]) / step).astype(int) - 1, 0, t.size - 4)
        columns = []
        for u in (np.asarray(self.x), np.asarray(self.y)):
            value = np.zeros(times.size)
            for j in range(4):
                w = np.ones(times.size)
                for m in range(4):
                    if m != j:
                        w *= (times - t[i + m]) / (t[i + j] - t[i + m])
                value += w * u[i + j]
            columns.append(value)
        return jnp.asarray(np.stack(columns, axis=-1))

    @property
    def samples_per_revolution(self) -> float:
        """Samples per shaft revolution, $2\\pi / (n\\,\\Delta t)$."""
        return float(TWO_PI / (self.speed * (self.t[1] - self.t[0])))

    @classmethod
    def from_csv(
        cls,
        path,
        *,
        time="t",
        probes=None,
        units="m",
        keyphasor=None,
        speed=None,
        resample=False,
    ) -> "Orbit":
        """Read an orbit from a CSV file of probe signals.

        The first line that is not a comment (lines starting with `#`, instrument metadata,
        are skipped, as are blank lines) names the columns; the order of columns is free,
        names are matched without regard to case, and a name may appear only once. Other
        columns are ignored. The file is UTF-8 (a leading byte-order mark is allowed).

        **Arguments:**

        - `path`: the CSV file.
        - `time`, `probes`, `units`, `keyphasor`, `speed`, `resample`: as for
          `Orbit.from_arrays`. The defaults read today's format: columns `t`, `x`, `y` in
          s and m, `speed=` given.

        **Returns:** the `Orbit`; for `probes={node: ...}`, a tuple of orbits, one a node.
        """
        path = Path(path)
        caller = f"Orbit.from_csv: {path}"
        try:
            # utf-8-sig: a byte-order mark (as spreadsheet programs write) is not part of
            # the first column's name.
            text = path.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError as err:
            raise ValueError(
                f"{caller}: not UTF-8 text (byte 0x{err.object[err.start]:02x} "
                f"at offset {err.start}: {err.reason}); save the file as UTF-8 (or ASCII)"
            ) from None
        lines = [
            line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")
        ]
        header = lines[0] if lines else ""
        names = [h.strip().strip('"').lower() for h in header.split(",")]
        pairs = node_probes(caller, probes)
        probes = {} if pairs else check_probes(caller, probes)
        columns_read = [c for mapping in pairs.values() for c in mapping] if pairs else probes
        wanted = [str(time).lower(), *(name.lower() for name in columns_read)]
        if keyphasor is not None:
            wanted.append(str(keyphasor).lower())
        missing = [c for c in wanted if c not in names]
        if missing:
            raise ValueError(
                f"{caller}: the header line must name the columns {', '.join(wanted)}; "
                f"missing {missing} in {header.strip()!r}"
            )
        repeated = sorted({name for name in names if names.count(name) > 1 and name})
        if repeated:
            raise ValueError(
                f"{caller}: the header names column(s) {', '.join(map(repr, repeated))} "
                f"more than once ({header.strip()!r}); which one is meant is ambiguous"
            )
        if len(lines) < 2:
            raise ValueError(f"{caller}: no data rows below the header {header.strip()!r}")
        try:
            data = np.loadtxt(lines[1:], delimiter=",", ndmin=2, dtype=np.float64)
        except ValueError as err:
            raise ValueError(f"{caller}: cannot read numbers: {err}") from None
        if data.shape[1] != len(names):
            raise ValueError(
                f"{caller}: {data.shape[1]} columns of data but {len(names)} in the header"
            )
        columns = {name: data[:, names.index(name)] for name in wanted}
        options = dict(
            time=str(time).lower(),
            units=units,
            keyphasor=None if keyphasor is None else str(keyphasor).lower(),
            speed=speed,
            resample=resample,
        )
        if pairs:
            return tuple(
                cls._from_columns(
                    caller,
                    columns,
                    probes={name.lower(): angle for name, angle in mapping.items()},
                    node=node,
                    **options,
                )
                for node, mapping in pairs.items()
            )
        return cls._from_columns(
            caller, columns, probes={name.lower(): a for name, a in probes.items()}, **options
        )

    @classmethod
    def from_arrays(
        cls,
        data,
        *,
        time="t",
        probes=None,
        units="m",
        keyphasor=None,
        speed=None,
        resample=False,
    ) -> "Orbit":
        """An orbit from probe signals already in memory (the columns of a record).

        **Arguments:**

        - `data`: a mapping column name -> 1-D array (a dict, an `np.load` archive, a
          pandas DataFrame, ...).
        - `time`: the name of the time column (s).
        - `probes`: mapping column name -> probe angle in degrees, counter-clockwise from
          $+x$ (x horizontal, y up, gravity along $-y$); each probe reads the displacement
          component along the unit vector toward it. Exactly two non-parallel probes, at
          any angles (`rotorjax._analysis._probes`: the 2x2 system solved). Default: columns `x`,
          `y` on the axes (`{"x": 0, "y": 90}`). Several probe pairs, one at each of
          several nodes (an XY pair at each bearing): `{node: (x_column, y_column), ...}`
          (the pair on the x and y axes) or `{node: {column: angle, column: angle}, ...}`;
          every pair shares the time column and the keyphasor.
        - `units`: the displacement columns' unit: `"m"`, `"mm"`, `"um"` or `"mil"`.
        - `keyphasor`: the name of a column that is nonzero on the samples of a
          once-per-revolution pulse. The speed comes from its rising edges (a record
          whose speed varies by more than `SPEED_TOLERANCE`, 1 % of a revolution, is
          refused, saying by how much), and time is re-referenced so that the first pulse
          is t = 0; samples before it are kept with negative times.
        - `speed`: the shaft speed (rad/s): required without `keyphasor`; with it,
          optional and checked against the pulses' speed.
        - `resample`: interpolate a non-uniformly sampled record (cubic, four neighbours)
          onto a uniform grid of its median interval; without it such a record is refused.

        The probes' zero is taken as the stator centre; a known offset is subtracted
        beforehand, an unknown one fitted with `identify(..., fit=(..., "probe_offset"))`.

        **Returns:** the `Orbit`; for `probes={node: ...}`, a tuple of orbits in the order
        of `probes`, each with its `node` (what `identify` takes as a record of several
        probe pairs).

        **Raises:** `ValueError` for a missing column, a node that is not an integer >= 0,
        a pair that does not name two columns.
        """
        if not hasattr(data, "__getitem__"):
            raise TypeError(
                f"Orbit.from_arrays: data must be a mapping column name -> array, got "
                f"{type(data).__name__}"
            )
        caller = "Orbit.from_arrays"
        pairs = node_probes(caller, probes)
        probes = {} if pairs else check_probes(caller, probes)
        columns_read = [c for mapping in pairs.values() for c in mapping] if pairs else probes
        wanted = [time, *columns_read, *([] if keyphasor is None else [keyphasor])]
        columns = {}
        for name in wanted:
            try:
                columns[name] = np.asarray(data[name], dtype=np.float64)
            except (KeyError, IndexError, ValueError):
                raise ValueError(f"{caller}: data has no column {name!r}") from None
        options = dict(time=time, units=units, keyphasor=keyphasor, speed=speed, resample=resample)
        if pairs:
            return tuple(
                cls._from_columns(caller, columns, probes=mapping, node=node, **options)
                for node, mapping in pairs.items()
            )
        return cls._from_columns(caller, columns, probes=probes, **options)

    @classmethod
    def _from_columns(
        cls, caller, columns, *, time, probes, units, keyphasor, speed, resample, node=None
    ):
        scale = unit_scale(caller, units)
        if not isinstance(resample, bool):
            raise TypeError(f"{caller}: resample must be True or False, got {resample!r}")
        for name, column in columns.items():
            if column.ndim != 1 or column.size != columns[time].size:
                raise ValueError(
                    f"{caller}: column {name!r} must be one-dimensional and as long as "
                    f"{time!r} ({columns[time].size}), got shape {column.shape}"
                )
            if not np.all(np.isfinite(column)):
                bad = int(np.flatnonzero(~np.isfinite(column))[0])
                raise ValueError(f"{caller}: column {name!r} is not finite at sample {bad}")
        t = columns[time]
        if t.size >= 2 and not np.all(np.diff(t) > 0):
            bad = int(np.flatnonzero(np.diff(t) <= 0)[0])
            raise ValueError(
                f"{caller}: {time} must be strictly increasing; {time}[{bad + 1}] = "
                f"{t[bad + 1]} <= {time}[{bad}] = {t[bad]}"
            )
        x, y = probes_to_xy(probes, [columns[name] * scale for name in probes])
        if keyphasor is not None:
            t0, pulse_speed = keyphasor_reference(caller, t, columns[keyphasor])
            if speed is not None:
                check_real(caller, "speed", speed, 0.0)
                if abs(float(speed) / pulse_speed - 1) > SPEED_TOLERANCE:
                    raise ValueError(
                        f"{caller}: speed={float(speed):.6g} rad/s disagrees with the "
                        f"keyphasor's {pulse_speed:.6g} rad/s by "
                        f"{100 * abs(float(speed) / pulse_speed - 1):.3g} %; omit speed="
                    )
            speed, t = pulse_speed, t - t0
        elif speed is None:
            raise ValueError(f"{caller}: pass speed= (rad/s) or a keyphasor= column")
        if resample and t.size >= 4:
            t, (x, y) = resample_uniform(t, [x, y])
        return cls(t, x, y, speed, node)

    @classmethod
    def from_npz(cls, path, *, speed=None) -> "Orbit":
        """Read an orbit from a NumPy `.npz` file with arrays `t`, `x`, `y` (s, m).

        The file is read with `allow_pickle=False`: a data file is never executed.

        **Arguments:**

        - `path`: the `.npz` file.
        - `speed`: shaft speed $n$ (rad/s); may be omitted when the file holds a scalar
          `speed`.

        **Returns:** the `Orbit`.
        """
        with np.load(Path(path), allow_pickle=False) as data:
            missing = [c for c in ("t", "x", "y") if c not in data.files]
            if missing:
                raise ValueError(
                    f"Orbit.from_npz: {path}: needs arrays t, x, y; missing {missing} "
                    f"(has {data.files})"
                )
            if speed is None:
                if "speed" not in data.files:
                    raise ValueError(
                        f"Orbit.from_npz: {path}: no 'speed' array in the file; pass speed="
                    )
                speed = float(data["speed"])
            return cls(data["t"], data["x"], data["y"], speed)

    def to_csv(self, path) -> None:
        """Write `t,x,y` with a header line (the format `from_csv` reads)."""
        table = np.stack([np.asarray(self.t), np.asarray(self.x), np.asarray(self.y)], axis=1)
        np.savetxt(Path(path), table, delimiter=",", header="t,x,y", comments="", fmt="%.17g")


register(
    Orbit,
    Layout(
        dims={"t": ("time",), "x": ("time",), "y": ("time",), "speed": ()},
        units={"t": "s", "x": "m", "y": "m", "speed": "rad/s"},
        long_names={
            "t": "time (keyphasor-aligned)",
            "x": "probe x",
            "y": "probe y",
            "speed": "shaft speed n",
        },
        coords=("t",),
    ),
)


def synthetic_orbit(
    params: RotorParams,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int = 340,
    keep: int = 40,
    samples_per_revolution: int = 64,
    noise: float = 0.0,
    seed: int = 0,
    rtol: float = 1e-11,
    atol: float = 1e-15,
    contact: AbstractHardLaw = HardContact(),
) -> Orbit:
    r"""A synthetic measured orbit: a hard contact law (default the paper's), tight
    tolerances, noise.

    Simulates Eqs. (12)-(13) with `contact` (default `HardContact()`) from the static deflection for
    `revolutions` revolutions and records the last `keep`, sampled
    `samples_per_revolution` times a revolution (the first `revolutions - keep` are the
    transient that reaches the attractor). Time restarts at 0 on a whole revolution, so
    the record is keyphasor-aligned. Independent Gaussian noise of standard deviation
    `noise * delta` is added to each probe.

    The data come from the hard law at tight tolerances, never from the smoothed law an
    identification fits with, so a fit to them is not an "inverse crime".

    **Arguments:**

    - `params`: the true `RotorParams`.
    - `speed_ratio` ($n/\bar\omega_n$) or `speed` (rad/s): exactly one.
    - `revolutions`: revolutions integrated in all; `keep`: the last ones recorded,
      1 <= keep <= revolutions; `samples_per_revolution`: samples per revolution.
    - `noise`: probe noise standard deviation as a fraction of the clearance delta, >= 0.
    - `seed`: seed of the noise generator.
    - `rtol`, `atol`: integrator tolerances (atol in metres).
    - `contact`: the hard law generating the record (`HardContact(...)`,
      `HertzContact(...)`; kc of `params` in its units, N/m^exponent).

    **Returns:** the `Orbit`.

    **Raises:** `RuntimeError` when the simulation fails (a synthetic record must not be
    plausible-looking garbage).
    """
    caller = "synthetic_orbit"
    revolutions = check_int(caller, "revolutions", revolutions, 1)
    keep = check_int(caller, "keep", keep, 1)
    if keep > revolutions:
        raise ValueError(f"{caller}: keep must be in [1, revolutions={revolutions}], got {keep}")
    samples_per_revolution = check_int(caller, "samples_per_revolution", samples_per_revolution, 1)
    check_int(caller, "seed", seed, 0)
    if isinstance(noise, bool) or not (
        isinstance(noise, (int, float)) and math.isfinite(noise) and noise >= 0
    ):
        raise ValueError(f"{caller}: noise must be a finite fraction of delta >= 0, got {noise!r}")
    if not isinstance(contact, AbstractHardLaw):
        raise TypeError(
            f"{caller}: contact must be a hard law (HardContact(...), HertzContact(...)), got "
            f"{contact!r}"
        )
    model = as_model(params, caller)
    resolve_speed(model, speed_ratio, speed, caller=caller)
    transient = revolutions - keep
    response = simulate(
        model,
        speed_ratio,
        speed=speed,
        revolutions=revolutions,
        keep=keep,
        samples_per_revolution=samples_per_revolution,
        contact=contact,
        rtol=rtol,
        atol=atol,
    )
    response.check()
    n = float(response.speed)
    tau = np.asarray(response.tau) - TWO_PI * transient
    ux, uy = np.asarray(response.ux), np.asarray(response.uy)
    rng = np.random.default_rng(seed)
    sigma = noise * float(model.clearance)
    x = ux + sigma * rng.standard_normal(ux.shape)
    y = uy + sigma * rng.standard_normal(uy.shape)
    return Orbit(tau / n, x, y, n)


def synthetic_probe_record(
    params: RotorParams,
    speed_ratio=None,
    *,
    speed=None,
    revolutions: int = 300,
    keep: int = 10,
    rate: float = 20000.0,
    probes=None,
    units: str = "um",
    probe_offset=(0.0, 0.0),
    imbalance_phase: float = 0.0,
    start_fraction: float = 0.37,
    noise: float = 0.0,
    pulse_samples: int = 3,
    clock: float = 12.5,
    seed: int = 0,
    rtol: float = 1e-11,
    atol: float = 1e-15,
) -> dict:
    r"""A synthetic raw probe record, as a data-acquisition system writes it.

    Simulates Eqs. (12)-(13) with the paper's hard law (`HardContact`, tight tolerances)
    with the imbalance force at `imbalance_phase` (rad) at every keyphasor pulse
    ($\tau = 2\pi k$), from the static deflection, for `revolutions - keep` revolutions of
    transient, then records `keep` revolutions starting `start_fraction` of a revolution after a
    pulse (mid-revolution), sampled at `rate` Hz (not a whole number of samples a
    revolution, in general). Each probe (`probes`, name -> angle in degrees, default
    `{"a": 45, "b": 135}`) reads $(x + o_x)\cos\theta + (y + o_y)\sin\theta$ plus Gaussian
    noise of standard deviation `noise * delta`, in `units`; $o$ = `probe_offset` (m) is the
    stator centre in the probes' frame. The keyphasor column `kp` is 1 on the
    `pulse_samples` samples from each pulse on, 0 elsewhere; the time column `t` is the
    acquisition clock, `clock` s at the first sample.

    **Returns:** a dict of columns `t`, the probe names, `kp` (what `Orbit.from_arrays`
    reads with `probes=`, `units=`, `keyphasor="kp"`; `write_csv` writes it). A failed
    simulation (step budget, divergence) is reported as every solve's is: NaN probe
    columns and a `RuntimeWarning` saying why.
    """
    caller = "synthetic_probe_record"
    revolutions = check_int(caller, "revolutions", revolutions, 1)
    if isinstance(keep, float) and not keep.is_integer():
        raise ValueError(f"{caller}: keep must be a whole number of revolutions, got {keep}")
    keep = check_int(caller, "keep", keep, 1, revolutions - 1)
    rate = check_real(caller, "rate", rate, 0.0)
    probes = check_probes(caller, {"a": 45.0, "b": 135.0} if probes is None else probes)
    scale = unit_scale(caller, units)
    check_real(caller, "start_fraction", start_fraction, -1e-12, 1.0)
    check_int(caller, "pulse_samples", pulse_samples, 1)
    if isinstance(noise, bool) or not (isinstance(noise, (int, float)) and noise >= 0):
        raise ValueError(f"{caller}: noise must be a fraction of delta >= 0, got {noise!r}")
    model = as_model(params, caller).with_imbalance_phase(jnp.asarray(float(imbalance_phase)))
    n = float(resolve_speed(model, speed_ratio, speed, caller=caller))
    transient = revolutions - keep
    tau0 = TWO_PI * (math.floor(transient) + start_fraction)
    count = int(keep * TWO_PI / n * rate)
    t_rec = tau0 / n + np.arange(count) / rate
    tau = n * t_rec
    # The plain PID control at the tight tolerances; the step budget covers every revolution.
    settings = Integration(
        HardContact(), default_solver(), rtol, atol, 4000, "pid", adjoint=_RECORD_ADJOINT
    )
    span = Span(0.0, float(tau[-1]), revolutions + 1)
    saveat = diffrax.SaveAt(ts=jnp.asarray(tau))
    sol, code = integrate(model, settings, jnp.asarray(n), model.initial_state(), span, saveat)
    if int(code) != 0:
        # Reported like every solve's failure: NaN data and a warning, not an exception.
        warnings.warn(
            f"rotorjax.{caller}: the simulation failed ({sol.result}); the probe columns are "
            "NaN: loosen rtol/atol, or check the parameters and the speed",
            RuntimeWarning,
            stacklevel=2,
        )
    ys = np.asarray(model.output(sol.ys)) if int(code) == 0 else np.full((tau.size, 4), np.nan)
    x, y = ys[:, 0] + float(probe_offset[0]), ys[:, 2] + float(probe_offset[1])
    rng = np.random.default_rng(seed)
    sigma = noise * float(model.clearance)
    columns = {"t": clock + t_rec - t_rec[0]}
    for name, s in zip(probes, xy_to_probes(probes, x, y)):
        columns[name] = (s + sigma * rng.standard_normal(s.shape)) / scale
    since_pulse = np.mod(tau, TWO_PI) / n
    columns["kp"] = (since_pulse < pulse_samples / rate).astype(np.float64)
    return columns


def write_csv(path, columns: dict, *, comments=()) -> None:
    """Write a dict of columns as CSV with a header line, after `# ` comment lines."""
    names = list(columns)
    table = np.stack([np.asarray(columns[k], dtype=np.float64) for k in names], axis=1)
    header = "".join(f"# {line}\n" for line in comments) + ",".join(names)
    np.savetxt(Path(path), table, delimiter=",", header=header, comments="", fmt="%.12g")
