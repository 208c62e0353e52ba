r"""The harmonic balance problem in the form `continuation`'s tracer follows.

`continuation(..., method="harmonic_balance")` traces $R(Z, \lambda) = 0$ (the harmonic
balance residual of `rotorjax._analysis._harmonic`, scaled coefficients $Z = X/\delta$
flattened) with the tracer that follows $P^k_\lambda(z) - z = 0$ for shooting: this module
answers it what `MapSetup` answers for the map. The multipliers come from Hill's method
(`hill_exponents`); the fold's test function is the sign of $\det(\partial R/\partial Z)$,
which changes where a real Floquet exponent crosses zero (as shooting's
$\det(M - I) = \det(\partial G/\partial z)$ does), period doubling and Neimark-Sacker are
shooting's products of the multipliers (`balance_tests`).

The period-$2k$ problem of a period-doubling point keeps the harmonics' frequencies: the
period-$k$ orbit's $H$ harmonics of $\tau/k$ are the even ones of the $2H$ of $\tau/(2k)$.
"""

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._model._contact import AbstractContact
from .._model._controls import set_control
from .._model._interface import AbstractModel
from .._custom_types import Scalar
from ._harmonic import BalanceSetup, hill_exponents, series, simulated_coefficients

# A period-doubling point located by the sign change of prod(mu + 1) is one only where a
# multiplier is this close to -1: Hill's selection of the multipliers can change between
# two points of a branch, and the product's sign with it.
_DOUBLING_TOL = 1e-2


def balance_tests(jz, mu: np.ndarray) -> dict:
    r"""The continuation's test functions at a point of Jacobian $\partial R/\partial Z$ =
    `jz` and Hill multipliers `mu`: fold, the sign of $\det(\partial R/\partial Z)$ times
    the geometric mean of its eigenvalues' moduli (zero where a real Floquet exponent
    crosses zero, whatever multipliers Hill's selection keeps); period doubling
    $\prod(\mu_i + 1)$ and Neimark-Sacker $\prod_{i<j}(\mu_i\mu_j - 1)$, as shooting's."""
    sign, log_det = np.linalg.slogdet(jz)
    size = len(mu)
    pairs = [mu[i] * mu[j] - 1.0 for i in range(size) for j in range(i + 1, size)]
    return {
        "fold": float(sign * np.exp(log_det / len(jz))),
        "period_doubling": float(np.real(np.prod(mu + 1.0))),
        "neimark_sacker": float(np.real(np.prod(pairs))),
    }


class BalanceMap(eqx.Module):
    """The harmonic balance problem of one branch, answering the tracer
    (`rotorjax._analysis._continuation`) as `MapSetup` does: the unknowns are the scaled
    coefficients, flattened."""

    model: AbstractModel
    speed: Scalar
    contact: AbstractContact
    name: str | None = eqx.field(static=True)
    period: int = eqx.field(static=True)
    harmonics: int = eqx.field(static=True)
    samples: int = eqx.field(static=True)
    windows: None = None  # no grazing windows: no integration to step finely

    @property
    def balance(self) -> BalanceSetup:
        return BalanceSetup(
            self.model,
            self.speed,
            self.contact,
            self.name,
            self.period,
            self.harmonics,
            self.samples,
        )

    @property
    def shape(self) -> tuple[int, int]:
        return (2 * self.harmonics + 1, self.model.state_size)

    def linearise(self, z, value=None):
        """(R, dR/dZ, dR/dvalue, ok), numpy, flattened."""
        r, jz, jv, _, ok = self.balance.linearise(np.reshape(z, self.shape), value)
        return np.ravel(r), jz, np.ravel(jv), ok

    def stability(self, jz):
        """(Hill's multipliers by decreasing modulus, the test functions)."""
        _, mu = hill_exponents(jz, self.model.state_size, self.period, self.harmonics)
        return mu, balance_tests(jz, mu)

    def accepts(self, kind: str, multipliers) -> bool:
        """Whether an event of `kind` located where Hill's multipliers are `multipliers` is
        one: a period doubling only with a multiplier near -1."""
        if kind == "period_doubling":
            return bool(np.min(np.abs(np.asarray(multipliers) + 1.0)) < _DOUBLING_TOL)
        return True

    def points(self, z, value=None):
        """(Poincaré points (period, s) scaled, max r/delta, r/delta samples, ok), numpy."""
        pts, peak, beyond, _, r = self.balance.summary(np.reshape(z, self.shape), value)
        delta = float(self.at(value)[0].clearance)
        ok = bool(np.all(np.isfinite(pts)) and np.all(np.isfinite(r)) and not beyond)
        return pts / delta, peak, r, ok

    def diverged(self, z, value=None) -> bool:
        return bool(self.balance.summary(np.reshape(z, self.shape), value)[2])

    def with_windows(self, r=None) -> "BalanceMap":
        return self

    def state(self, z):
        """The scaled state at tau = 0 of the flattened coefficients `z`."""
        return np.asarray(series(np.reshape(z, self.shape), 0.0, self.period))

    def unknowns(self, z, value=None):
        """The flattened scaled coefficients of the orbit through the scaled state `z` at
        tau = 0: the harmonics of `period` revolutions simulated from it (NaN where the
        simulation failed)."""
        model, speed = self.at(value)
        x0 = jnp.asarray(z) * float(model.clearance)
        out = simulated_coefficients(model, speed, x0, self.period, self.harmonics, self.contact)
        return np.full(int(np.prod(self.shape)), np.nan) if out is None else np.ravel(out)

    def doubled(self, r=None) -> "BalanceMap":
        """The period-2k problem, with 2H harmonics of tau/(2k) (the same frequencies)."""
        return BalanceMap(
            self.model,
            self.speed,
            self.contact,
            self.name,
            2 * self.period,
            2 * self.harmonics,
            2 * self.samples,
        )

    def embed_doubled(self, z):
        """The flattened period-k coefficients as the period-2k problem's: harmonic h of
        tau/k is harmonic 2h of tau/(2k) (the norm is kept)."""
        h, s = self.harmonics, self.model.state_size
        x = np.reshape(z, (2 * h + 1, s))
        out = np.zeros((4 * h + 1, s))
        out[0] = x[0]
        out[2 : 2 * h + 1 : 2] = x[1 : h + 1]  # cosines 2, 4, ..., 2H
        out[2 * h + 2 :: 2] = x[h + 1 :]  # sines 2, 4, ..., 2H
        return np.ravel(out)

    def doubling_direction(self, z, value, jz):
        """The direction in the period-2k unknowns along which the doubled branch leaves a
        period-doubling point: the right singular vector of the doubled problem's Jacobian
        there, among the two of least singular value, with most weight on the odd
        harmonics (the new ones; the other is the branch's own direction)."""
        doubled = self.doubled()
        _, j2, _, _ = doubled.linearise(self.embed_doubled(z), value)
        _, _, vt = np.linalg.svd(j2)
        h2, s = doubled.harmonics, self.model.state_size
        odd = np.zeros((2 * h2 + 1, s), dtype=bool)
        odd[1 : h2 + 1 : 2] = True
        odd[h2 + 1 :: 2] = True
        candidates = vt[-2:]
        weight = [np.sum(v[np.ravel(odd)] ** 2) for v in candidates]
        return candidates[int(np.argmax(weight))]

    def at(self, value):
        """(model, speed) at control value `value`."""
        if value is None:
            return self.model, self.speed
        return set_control(self.model, self.speed, self.name, jnp.asarray(value))
