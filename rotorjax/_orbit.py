r"""Measured orbits: proximity-probe records of the rotor, and synthetic ones for testing.

An orbit is two orthogonal displacement signals $x(t), y(t)$ (m) sampled at times $t$ (s)
at a constant shaft speed $n$ (rad/s). Time is keyphasor-aligned: $t = 0$ is a keyphasor
pulse, so that the imbalance force is $m e n^2(\cos nt, \sin nt)$ as in Eqs. (10)-(11) and
$\tau = n t$ is the imbalance phase of the scaled equations (12)-(13).
"""

import math
from pathlib import Path

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from ._contact import AbstractHardLaw, HardContact
from ._custom_types import Scalar, Taus
from ._misc import check_int, resolve_speed
from ._params import RotorParams
from ._solve import TWO_PI, simulate

# A record shorter than this many revolutions holds too little of the orbit to fit to.
MIN_REVOLUTIONS = 2.0
# Sampling intervals may differ from their median by this fraction (probe-clock jitter).
SAMPLING_TOLERANCE = 1e-3


def _as_float(x):
    return jnp.asarray(x, dtype=jnp.float64)


class Orbit(eqx.Module):
    """A measured orbit: two orthogonal proximity probes at a constant shaft speed.

    **Fields:**

    - `t`: sample times (s), strictly increasing, uniformly sampled (to
      `SAMPLING_TOLERANCE` relative), keyphasor-aligned (the imbalance phase is
      `speed * t`).
    - `x`, `y`: rotor displacements (m) along the support's x and y axes (y up, gravity in
      -y), the probes' DC gap removed so that 0 is the stator centre.
    - `speed`: shaft speed $n$ (rad/s), > 0.

    Validated on construction: finite values, matching shapes, strictly increasing and
    uniform sampling, at least `MIN_REVOLUTIONS` revolutions. Bad data raise `ValueError`.
    """

    t: Taus = eqx.field(converter=_as_float)
    x: Taus = eqx.field(converter=_as_float)
    y: Taus = eqx.field(converter=_as_float)
    speed: Scalar = eqx.field(converter=_as_float)

    def __check_init__(self):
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
                "resample the record first"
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
    def samples_per_revolution(self) -> float:
        """Samples per shaft revolution, $2\\pi / (n\\,\\Delta t)$."""
        return float(TWO_PI / (self.speed * (self.t[1] - self.t[0])))

    @classmethod
    def from_csv(cls, path, *, speed) -> "Orbit":
        """Read an orbit from a CSV file with a header line naming columns `t,x,y`.

        Other columns are ignored; the order of columns is free; a column name may appear
        only once. The file is UTF-8 (a leading byte-order mark is allowed). Units: s and m.

        **Arguments:**

        - `path`: the CSV file.
        - `speed`: shaft speed $n$ (rad/s).

        **Returns:** the `Orbit`.
        """
        path = Path(path)
        try:
            # utf-8-sig: a byte-order mark (as spreadsheet programs write) is not part of
            # the first column's name.
            text = path.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError as err:
            raise ValueError(
                f"Orbit.from_csv: {path}: not UTF-8 text (byte 0x{err.object[err.start]:02x} "
                f"at offset {err.start}: {err.reason}); save the file as UTF-8 (or ASCII)"
            ) from None
        lines = text.splitlines()
        header = lines[0] if lines else ""
        names = [h.strip().strip('"').lower() for h in header.split(",")]
        missing = [c for c in ("t", "x", "y") if c not in names]
        if missing:
            raise ValueError(
                f"Orbit.from_csv: {path}: the header line must name the columns t, x, y; "
                f"missing {missing} in {header.strip()!r}"
            )
        repeated = sorted({name for name in names if names.count(name) > 1 and name})
        if repeated:
            raise ValueError(
                f"Orbit.from_csv: {path}: the header names column(s) {', '.join(map(repr, repeated))} "
                f"more than once ({header.strip()!r}); which one is meant is ambiguous"
            )
        try:
            data = np.loadtxt(lines[1:], delimiter=",", ndmin=2, dtype=np.float64)
        except ValueError as err:
            raise ValueError(f"Orbit.from_csv: {path}: cannot read numbers: {err}") from None
        if data.shape[1] != len(names):
            raise ValueError(
                f"Orbit.from_csv: {path}: {data.shape[1]} columns of data but "
                f"{len(names)} in the header"
            )
        cols = {name: data[:, names.index(name)] for name in ("t", "x", "y")}
        return cls(cols["t"], cols["x"], cols["y"], speed)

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

    def to_xarray(self):
        """This result as a labelled `xarray.Dataset`: named dimensions, coordinates,
        units, the parameters as attributes (see `rotorjax.save`, which writes it)."""
        from ._io import to_xarray

        return to_xarray(self)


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
    resolve_speed(params, speed_ratio, speed, caller=caller)
    transient = revolutions - keep
    response = simulate(
        params, speed_ratio, speed=speed, revolutions=revolutions, keep=keep,
        samples_per_revolution=samples_per_revolution, contact=contact, rtol=rtol, atol=atol,
    )  # fmt: skip
    response.check()
    n = float(response.speed)
    tau = np.asarray(response.tau) - TWO_PI * transient
    ux, uy = np.asarray(response.ux), np.asarray(response.uy)
    rng = np.random.default_rng(seed)
    sigma = noise * float(params.delta)
    x = ux + sigma * rng.standard_normal(ux.shape)
    y = uy + sigma * rng.standard_normal(uy.shape)
    return Orbit(tau / n, x, y, n)
