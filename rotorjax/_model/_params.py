"""Rotor, support and stator parameters (SI units), Eqs. (1)-(13)."""

import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._custom_types import Scalar


def _as_float(x):
    return jnp.asarray(x, dtype=jnp.float64)


def _field(name: str):
    """A float64 field whose converter names `name` when the value is not numeric."""

    def convert(x):
        if isinstance(x, (str, bytes)) or (
            not isinstance(x, jax.core.Tracer) and np.asarray(x).dtype.kind not in "biuf"
        ):
            raise TypeError(
                f"RotorParams: {name} must be a real number (or an array of them), got {x!r}"
            )
        return _as_float(x)

    return convert


def concrete_value(x) -> np.ndarray | None:
    """The value of ``x`` as numpy, or None when ``x`` is traced (inside jit/vmap/grad)."""
    if isinstance(x, jax.core.Tracer):
        return None
    try:
        return np.asarray(x, dtype=np.float64)
    except Exception:  # an abstract value we cannot read: leave it to the trace
        return None


class ParameterError(ValueError):
    """A parameter value out of range; `name` is the field (for messages that name where
    the value came from, e.g. the attribute of a result file)."""

    def __init__(self, name: str, message: str):
        super().__init__(message)
        self.name = name


# name -> (lower bound, bound is strict, what the bound means to a user)
BOUNDS = {
    "m": (0.0, True, "rotor mass m must be > 0 kg"),
    "delta": (0.0, True, "radial clearance delta must be > 0 m"),
    "kxx": (0.0, False, "direct support stiffness kxx must be >= 0 N/m"),
    "kyy": (0.0, False, "direct support stiffness kyy must be >= 0 N/m"),
    "c": (0.0, False, "viscous damping c must be >= 0 N s/m"),
    "e": (0.0, False, "mass eccentricity e must be >= 0 m"),
    "kc": (0.0, False, "contact stiffness kc must be >= 0 N/m"),
    "mu": (0.0, False, "friction coefficient mu must be >= 0"),
}


class RotorParams(eqx.Module):
    r"""Parameters of the asymmetrically supported 2-DOF rotor with stator contact.

    The model of Varney & Green (2015), Eqs. (10)-(11):

    $$m\ddot u_x + c\dot u_x + k_{xx}u_x + k_{xy}u_y + F_{Cx} = m e n^2\cos nt$$
    $$m\ddot u_y + c\dot u_y + k_{yy}u_y + k_{xy}u_x + F_{Cy} = m e n^2\sin nt - m g$$

    with the contact force of Eqs. (3)-(9) acting when $r = \sqrt{u_x^2+u_y^2} > \delta$.

    All values are SI. Each field is stored as a float64 array, so a parameter set can be
    batched (``jax.vmap``), differentiated (``jax.grad``) and passed to jitted functions
    without recompiling for every new value.

    **Arguments:**

    - `m`: rotor mass (kg), > 0.
    - `kxx`, `kyy`: direct support stiffnesses (N/m), >= 0.
    - `kxy`: cross-coupling support stiffness (N/m), any sign; $k_{yx} = k_{xy}$.
    - `c`: viscous damping (N s/m), >= 0.
    - `e`: mass eccentricity (m), >= 0 (the paper's $\epsilon$).
    - `delta`: radial rotor-stator clearance (m), > 0.
    - `mu`: Coulomb friction coefficient, >= 0.
    - `kc`: contact stiffness (N/m), >= 0.
    - `g`: gravitational acceleration (m/s^2) acting in $-y$; `g=0` switches gravity off.

    Concrete values are validated: a bad value raises `ValueError` naming the parameter and
    its allowed range. A support stiffness matrix that is not positive definite is allowed
    (a user may study it) but warned about. Traced values (inside `jit`, `vmap`, `grad`) pass
    unchecked.
    """

    m: Scalar = eqx.field(converter=_field("m"))
    kxx: Scalar = eqx.field(converter=_field("kxx"))
    kyy: Scalar = eqx.field(converter=_field("kyy"))
    kxy: Scalar = eqx.field(converter=_field("kxy"))
    c: Scalar = eqx.field(converter=_field("c"))
    e: Scalar = eqx.field(converter=_field("e"))
    delta: Scalar = eqx.field(converter=_field("delta"))
    mu: Scalar = eqx.field(converter=_field("mu"))
    kc: Scalar = eqx.field(converter=_field("kc"))
    g: Scalar = eqx.field(converter=_field("g"), default=9.81)

    def __check_init__(self):
        values = {}
        for name in ("m", "kxx", "kyy", "kxy", "c", "e", "delta", "mu", "kc", "g"):
            value = concrete_value(getattr(self, name))
            if value is None:
                continue
            if not np.all(np.isfinite(value)):
                raise ParameterError(name, f"RotorParams: {name} must be finite, got {value}")
            values[name] = value
        for name, (lower, strict, meaning) in BOUNDS.items():
            if name not in values:
                continue
            bad = values[name] <= lower if strict else values[name] < lower
            if np.any(bad):
                raise ParameterError(name, f"RotorParams: {meaning}, got {name}={values[name]}")
        if all(k in values for k in ("kxx", "kyy", "kxy")):
            kxx, kyy, kxy = values["kxx"], values["kyy"], values["kxy"]
            if np.any((kxx <= 0) | (kyy <= 0) | (kxx * kyy - kxy**2 <= 0)):
                warnings.warn(
                    "RotorParams: the support stiffness matrix [[kxx, kxy], [kxy, kyy]] is "
                    f"not positive definite (kxx={kxx}, kyy={kyy}, kxy={kxy}); the "
                    "non-contacting rotor has no stable static position, and its static "
                    "deflection (simulate's default x0) is a saddle point that may lie "
                    "outside the clearance: consider passing x0 explicitly.",
                    stacklevel=3,
                )

    @property
    def observes_rub(self) -> bool:
        """Whether the observed output is the rub's (the disc: always, one node)."""
        return True

    @property
    def omega_xx(self) -> Scalar:
        r"""$\omega_{xx} = \sqrt{k_{xx}/m}$ (rad/s), Eqs. (12)-(13)."""
        return jnp.sqrt(self.kxx / self.m)

    @property
    def omega_yy(self) -> Scalar:
        r"""$\omega_{yy} = \sqrt{k_{yy}/m}$ (rad/s), Eqs. (12)-(13)."""
        return jnp.sqrt(self.kyy / self.m)

    @property
    def omega_bar(self) -> Scalar:
        r"""Mean natural frequency $\bar\omega_n = (\omega_{xx}+\omega_{yy})/2$ (rad/s).

        For a symmetric support this is $\omega_n = \sqrt{k/m}$; shaft speeds are quoted as
        the speed ratio $n/\bar\omega_n$ throughout.
        """
        return 0.5 * (self.omega_xx + self.omega_yy)

    @property
    def omega_c(self) -> Scalar:
        r"""Contact frequency $\omega_c = \sqrt{k_c/m}$ (rad/s), Eq. (12)."""
        return jnp.sqrt(self.kc / self.m)

    @property
    def zeta(self) -> Scalar:
        r"""Mean damping ratio $\zeta = c / (2 m \bar\omega_n)$, Eqs. (12)-(13)."""
        return self.c / (2.0 * self.m * self.omega_bar)

    @property
    def static_deflection(self) -> tuple[Scalar, Scalar]:
        r"""Static deflection $(u_x, u_y)$ (m) of the linear support under gravity.

        Solves $K u = (0, -m g)$, ignoring the stator (the paper's initial condition).
        """
        det = self.kxx * self.kyy - self.kxy**2
        ux = self.kxy * self.m * self.g / det
        uy = -self.kxx * self.m * self.g / det
        return ux, uy

    def speed(self, speed_ratio) -> Scalar:
        r"""Shaft speed $n$ (rad/s) for the speed ratio $n/\bar\omega_n$."""
        return jnp.asarray(speed_ratio) * self.omega_bar
